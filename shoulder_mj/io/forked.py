"""Work on the other core: a function run in a forked child process while the caller goes on
(`simulate`'s 3-DOF run beside the six-DOF one, the figures beside view.html)."""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import TypeVar

from shoulder_mj.errors import ShoulderModelError

T = TypeVar("T")


def usable_cores() -> int:
    """The cores this process may run on (its affinity where the system has one)."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") \
        else os.cpu_count() or 1


def spare_core() -> bool:
    """Whether this process may run on more than one core (a fork would not overlap else)."""
    return usable_cores() > 1


def forked(function: Callable[[], T], what: str) -> Callable[[], T]:
    """Start `function` in a forked child; the returned call waits for its result. An error of
    the package's kinds in the child is raised again here as it was; any other is raised as a
    ShoulderModelError naming `what` and the error."""
    import multiprocessing

    context = multiprocessing.get_context("fork")
    receive, send = context.Pipe(duplex=False)

    def run() -> None:
        try:
            send.send(("ok", function()))
        except ShoulderModelError as error:
            send.send(("error", error))
        except BaseException as error:  # noqa: BLE001 - reported to the parent
            send.send(("error", ShoulderModelError(f"{what}: {type(error).__name__}: {error}")))

    child = context.Process(target=run, daemon=True)  # ended with this process
    child.start()
    send.close()

    def result() -> T:
        try:
            status, value = receive.recv()
        except EOFError:
            status, value = "error", ShoulderModelError(
                f"{what}: the process ended with code {child.exitcode}")
        finally:
            child.join()
            receive.close()
        if status != "ok":
            raise value
        return value

    return result
