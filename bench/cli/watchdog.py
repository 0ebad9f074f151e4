"""``--time-limit`` as the whole command's cap, held even where a phase cannot stop (issue 24).

The solver gets what is left of the cap once start-up is paid and stops itself there; what it
cannot stop in time (an import, a kernel compile, a call in C under a loaded machine) is not
waited for. At the cap, less :func:`exit_margin` for the output and the exit, the watchdog
prints the fallback result (the greedy plan, ``stopped_by: "wall_clock"``, ``wall_cuts:
"command"``), kills the solver's child processes and ends the process without the
interpreter's teardown. Whichever of the solver and the watchdog is first prints; the other
prints nothing. When the cap is not hit the watchdog never acts, so the budget alone decides.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import replace

from instances.result import Result

_COMMAND = {"program": False, "t0": time.monotonic()}


def command_started(program: bool) -> None:
    """Called by ``main``: as the ``agvbench`` program the cap counts from the process's start
    (interpreter and imports included); in process (tests, ``main(argv)``) from now."""
    _COMMAND.update(program=program, t0=time.monotonic())


def is_program() -> bool:
    return bool(_COMMAND["program"])


def command_age() -> float:
    """Seconds the command has run: as the program, the process's age from /proc (Linux;
    else from ``main``), in process since ``main`` was called."""
    if is_program():
        age = process_age()
        if age is not None:
            return age
    return time.monotonic() - _COMMAND["t0"]


def process_age() -> float | None:
    """Seconds since this process started (/proc, Linux), else ``None``."""
    try:
        with open("/proc/self/stat") as f:
            ticks = int(f.read().rpartition(")")[2].split()[19])  # field 22: starttime
        with open("/proc/uptime") as f:
            uptime = float(f.read().split()[0])
        return max(0.0, uptime - ticks / os.sysconf("SC_CLK_TCK"))
    except (OSError, ValueError, IndexError):
        return None


def exit_margin(cap: float) -> float:
    """Seconds kept for printing the result and leaving: the watchdog fires this early."""
    return min(0.5, 0.05 * cap)


def solver_margin(cap: float) -> float:
    """Seconds the solver's own deadline keeps before the cap: its finishing steps (the last
    phase's overrun, the schedule's evaluation) and the output, so that on a quiet machine
    the solver's own result is the one printed."""
    return min(1.5, 0.15 * cap)


def fast_exit(code: int) -> None:
    """Flush and end the process at once: no module teardown (seconds under load)."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def as_fallback(res: Result, method: str) -> Result:
    """``res`` (the greedy plan) as ``method``'s result when the command's wall cap cut it."""
    stats = replace(
        res.stats, stopped_by="wall_clock", wall_cuts=("command",), incumbent_source=res.method
    )
    return replace(res, method=method, stats=stats)


class CapGuard:
    """A thread that, at monotonic time ``at``, ends the process through ``leave`` with the
    exit code of ``act()`` (what it prints in the command's place), killing the command's child
    processes first -- unless the command :meth:`claim`-ed its own output before. Whichever is
    first prints; the other prints nothing."""

    def __init__(
        self, at: float, act: Callable[[], int], leave: Callable[[int], None] = fast_exit
    ) -> None:
        self._at, self._act, self._leave = at, act, leave
        self._lock = threading.Lock()
        self._done = threading.Event()
        self._thread = threading.Thread(target=self._run, name="agvbench-cap", daemon=True)

    def start(self) -> CapGuard:
        self._thread.start()
        return self

    def claim(self) -> None:
        """The command's own output is ready: from now on the guard never acts (if it is
        acting already, the process is ending and this call never returns)."""
        self._lock.acquire()
        self._done.set()

    def join(self) -> None:
        self._thread.join()

    def _run(self) -> None:
        if self._done.wait(max(0.0, self._at - time.monotonic())):
            return
        if not self._lock.acquire(blocking=False):
            return  # the command's own output is being written
        for child in mp.active_children():  # e.g. a killable LP (models/killable.py)
            child.kill()
        code = self._act()
        self._done.set()
        self._leave(code)


class Watchdog(CapGuard):
    """Prints ``finish(fallback)`` and exits through ``leave`` at monotonic time ``at``,
    unless :meth:`finish` got there first. The fallback is awaited if it is not ready yet
    (the greedy plan: a bounded, cheap step), so a plan always comes out."""

    def __init__(
        self,
        at: float,
        finish: Callable[[Result], int],
        leave: Callable[[int], None] = fast_exit,
    ) -> None:
        super().__init__(at, self._print_fallback, leave)
        self._finish = finish
        self._ready = threading.Event()
        self._fallback: Result | None = None

    def start(self) -> Watchdog:
        super().start()
        return self

    def offer(self, res: Result, method: str) -> None:
        """The plan of ``res`` as ``method``'s result if the cap is hit."""
        self._fallback = as_fallback(res, method)
        self._ready.set()

    def finish(self, res: Result) -> int:
        """The solver's own result: printed unless the watchdog is printing (it then ends
        the process and this call never returns)."""
        self.claim()
        return self._finish(res)

    def _print_fallback(self) -> int:
        self._ready.wait()  # offered by the command right after start: never long
        assert self._fallback is not None
        return self._finish(replace(self._fallback, runtime_s=command_age()))


#: seconds past the cap (or past the backstop's start, if start-up spent the cap) before the
#: backstop acts: the episode's own stop, after its slot, comes first
BACKSTOP_GRACE_S = 1.0


class Backstop(CapGuard):
    """The cap of a command that checks it itself, but only between steps (``simulate``:
    after every slot): a step that cannot stop -- the first use compiling the SA kernels,
    about 15-25 s of CPU -- would carry the command past it. At ``at`` (the cap plus
    :data:`BACKSTOP_GRACE_S`) it prints ``message`` (one line) and ends the process, exit 1,
    unless the command has :meth:`claim`-ed its output first."""

    def __init__(self, at: float, message: str, leave: Callable[[int], None] = fast_exit):
        super().__init__(at, self._say, leave)
        self._message = message

    def start(self) -> Backstop:
        super().start()
        return self

    def _say(self) -> int:
        print(self._message, file=sys.stderr)
        return 1
