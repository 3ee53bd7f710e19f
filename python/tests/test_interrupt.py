"""Ctrl-C stops a render within a second; a raising progress callback too."""

import _thread
import threading
import time

import pytest

import stochray

# About ten seconds of rendering on two cores: far longer than any wait below.
LONG = dict(spp=1024, size=(128, 128), threads=2)


def test_ctrl_c_interrupts_a_render_within_a_second(scene_text):
    interrupted_at = []

    def interrupt():
        interrupted_at.append(time.monotonic())
        _thread.interrupt_main()  # as Ctrl-C: SIGINT's handler runs in the main thread

    timer = threading.Timer(0.5, interrupt)
    timer.start()
    started = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        stochray.render(scene_text, **LONG)
    stopped = time.monotonic()
    timer.join()
    assert interrupted_at, "the render ended before the interrupt"
    assert stopped - interrupted_at[0] < 1.0
    assert stopped - started < 2.0


def test_an_exception_in_the_progress_callback_stops_the_render(scene_text):
    class Enough(Exception):
        pass

    def progress(done, total):
        raise Enough

    started = time.monotonic()
    with pytest.raises(Enough):
        stochray.render(scene_text, progress=progress, **LONG)
    assert time.monotonic() - started < 2.0
