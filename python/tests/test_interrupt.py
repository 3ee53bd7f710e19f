"""Ctrl-C stops a render within a second; a raising progress callback too."""

import _thread
import threading
import time

import pytest

import stochray

# 16.8 M samples, several seconds on two cores: far longer than any wait
# below. Its 256 tiles of 16x16 pixels take a few hundredths of a second each,
# and a cancelled render finishes the tiles in flight.
LONG = dict(spp=256, size=(256, 256), threads=2)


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
