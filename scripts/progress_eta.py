#!/usr/bin/env python3
"""How right the progress bar's time left is: runs a command on a pseudo
terminal (so the bar is drawn), reads each "NN% ... eta Ns" it draws, and
prints, at every tenth of the way, the time left it showed beside the time
the command actually went on for.

    python3 scripts/progress_eta.py target/release/stochray render \\
        examples/seed/model1-spec30.ray -o eta.png
"""
import os
import pty
import re
import sys
import time

BAR = re.compile(rb"(\d+)%[^\r\n]*?eta (\d+)(s|m|h)")
UNIT = {b"s": 1, b"m": 60, b"h": 3600}


def main(command):
    pid, fd = pty.fork()
    if pid == 0:
        os.execvp(command[0], command)
    start = time.time()
    readings = []
    while True:
        try:
            data = os.read(fd, 4096)
        except OSError:
            break
        if not data:
            break
        now = time.time() - start
        for m in BAR.finditer(data):
            readings.append((now, int(m.group(1)), int(m.group(2)) * UNIT[m.group(3)]))
    os.waitpid(pid, 0)
    end = time.time() - start
    print(f"command took {end:.1f} s")
    shown = set()
    for now, percent, eta in readings:
        if percent < 5 or percent // 10 in shown:
            continue
        shown.add(percent // 10)
        print(f"{percent:3d}% at {now:5.1f} s: time left shown {eta:4d} s, actually {end - now:6.1f} s")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
