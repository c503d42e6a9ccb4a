"""Starting an Xvfb of one's own for the Python tests and benchmarks (tests/support).

The display number is the one Xvfb picks (-displayfd), so runs beside each other never share a
display. The C++ tests' counterpart is tests/support/voxwall/test/XvfbServer.h.
"""
import os
import select
import subprocess


def start_xvfb(screen="1024x768x24", timeout=15):
    """(process, ":N"); the display is "" when Xvfb did not say its number within `timeout` s."""
    r, w = os.pipe()
    proc = subprocess.Popen(["Xvfb", "-displayfd", str(w), "-screen", "0", screen,
                             "-nolisten", "tcp", "-noreset"], pass_fds=[w],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(w)
    number = b""
    while select.select([r], [], [], timeout)[0]:
        c = os.read(r, 1)
        if not c or c == b"\n":
            break
        number += c
    os.close(r)
    return proc, ":" + number.decode() if number else ""
