"""One progress bar for every long command: on stderr when it is a terminal, silent otherwise
(logs and pipes get no control characters)."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable

WIDTH = 30


def progress_bar(label: str, stream=None) -> Callable[[int, int], None]:
    """A callback `report(done, total)` drawing `label [#####.....] done/total  12 s`; it
    redraws at most ~20 times a second and ends the line when done == total."""
    stream = stream if stream is not None else sys.stderr
    if not (hasattr(stream, "isatty") and stream.isatty()):
        return lambda done, total: None
    started = time.perf_counter()
    last = [0.0]

    def report(done: int, total: int) -> None:
        now = time.perf_counter()
        if done < total and now - last[0] < 0.05:
            return
        last[0] = now
        filled = WIDTH * done // max(total, 1)
        stream.write(f"\r{label} [{'#' * filled}{'.' * (WIDTH - filled)}] {done}/{total}"
                     f"  {now - started:.0f} s" + ("\n" if done >= total else ""))
        stream.flush()

    return report
