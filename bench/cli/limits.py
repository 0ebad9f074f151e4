"""The documented range of every numeric flag, checked before a command does any work.

Each integer or float option of every command has a range here (``FLAG_RANGES`` by flag
name, ``COMMAND_RANGES`` where one command's flag differs; the ``simulate`` flags take
the bounds of their :class:`sim.config.SimConfig` field). :func:`bound_commands` appends
the range to the option's help and wraps each command so that a value outside it (or a
non-finite float) is one line naming the flag, exit 2. The bounds fit the arithmetic
behind a flag: int64 at most, tighter where an allocation or a product follows.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from instances.errors import InputError
from instances.limits import INT64_MAX, MAX_TIME
from instances.schema import MAX_TASKS

MAX_THREADS = 256  # CP-SAT/HiGHS worker threads (an int32 in their parameters)
MAX_WORKERS = 256  # processes of a sweep's pool
MAX_SECONDS = 10**6  # any time limit or lease: 11.6 days, past any run
MAX_AGENTS = 10_000  # AGVs of a channel/MAPD run (per-AGV arrays, K x slots traces)


@dataclass(frozen=True)
class Range:
    """``lo <= value <= hi`` (``lo < value`` when ``open_lo``)."""

    lo: float
    hi: float
    open_lo: bool = False

    def check(self, value: float, flag: str) -> None:
        if isinstance(value, float) and not math.isfinite(value):
            raise InputError(f"must be finite, got {value}", field=flag)
        if self.open_lo and not value > self.lo:
            raise InputError(f"must be > {_num(self.lo)}, got {value}", field=flag)
        if not value >= self.lo:
            raise InputError(f"must be >= {_num(self.lo)}, got {value}", field=flag)
        if not value <= self.hi:
            raise InputError(f"must be <= {_num(self.hi)}, got {_short(value)}", field=flag)

    def describe(self) -> str:
        lo = f"{_num(self.lo)} <" if self.open_lo else f"{_num(self.lo)} <="
        return f"(range: {lo} x <= {_num(self.hi)})"


def _num(x: float) -> str:
    if isinstance(x, float) and not x.is_integer():
        return f"{x:g}"
    x = int(x)
    return f"{x:,}" if x < 10**12 else ("2^63-1" if x == INT64_MAX else f"{x:.3g}")


def _short(value: float) -> str:
    text = str(value)
    return text if len(text) <= 24 else f"{text[:10]}...({len(text)} digits)"


SECONDS = Range(0, MAX_SECONDS, open_lo=True)
SEED = Range(0, INT64_MAX)
GEN_INT = Range(-MAX_TIME, MAX_TIME)  # generate's own checks name the lower bounds
PROBABILITY = Range(0.0, 1.0)

FLAG_RANGES: dict[str, Range] = {
    "--seed": SEED,
    "--first-seed": SEED,
    "--threads": Range(1, MAX_THREADS),
    "--workers": Range(1, MAX_WORKERS),
    "--lease": SECONDS,
    "--time-limit": SECONDS,
    "--mrta-time-limit": SECONDS,
    "--cpsat-limit": SECONDS,
    "--milp-limit": SECONDS,
    "--sa-time": SECONDS,
    "--relax-time": SECONDS,
    "--sigma": PROBABILITY,
    "--alpha": Range(0.0, 1.0, open_lo=True),
    "--t0": Range(0.0, 1e12, open_lo=True),
    "--t-end": Range(0.0, 1e12, open_lo=True),
    "--iterations": Range(1, 10**9),
    "--sa-steps": Range(0, 10**9),  # 0: no SA pass
    "--sa-restarts": Range(1, 10_000),
    "--sa-seeds": Range(1, 1000),
    "--paper-agents": Range(1, 1000),
    "--min-agents": Range(1, 1000),
    "--step": Range(1, 1000),
    "--agents": Range(1, MAX_AGENTS),
    "--tasks": Range(1, MAX_TASKS),
    "--runs": Range(1, 1000),
    "--max-timesteps": Range(1, 10**7),
    "--frequency": Range(1e-6, 1e6, open_lo=True),
    "--channels": Range(1, 10_000),
    "--select": Range(1, 64),
    "--interval": Range(1, 10**6),
    "--slots": Range(1, 10**8),
    "--mc-slots": Range(2, 10**8),
    "--deadline-slack": Range(1.0, 1000.0),
    "--animate-every": Range(1, 10**6),
    "--work": Range(0.0, 1e7, open_lo=True),  # CP-SAT's deterministic time (its own units)
}
#: ``"command --flag"`` where a command's flag differs from the shared one
COMMAND_RANGES: dict[str, Range] = {
    "demo --agents": Range(1, 1000),
    "table bound-probes --relax-time": Range(0.0, MAX_SECONDS),
    "channel inspect --agents": Range(1, 10**6),
    "channel analytic --agents": Range(1, 10**6),
    "channel trace --agents": Range(1, 10**6),  # and slots x K <= 10^8 (sim.trace_io)
}


#: command -> flag -> range, filled by the commands whose flags are generated from pydantic
#: models (bench.cli.model_options): the bounds of the field each flag sets
MODEL_RANGES: dict[str, dict[str, Range]] = {}


def range_of(command: str, flag: str, kind: type) -> Range | None:
    """The documented range of ``flag`` of ``command`` (``"table exact"``), or None."""
    if flag in (generated := MODEL_RANGES.get(command, {})):
        return generated[flag]
    if command == "generate" and kind is int:  # a field without bounds: generate checks it
        return GEN_INT
    return COMMAND_RANGES.get(f"{command} {flag}") or FLAG_RANGES.get(flag)


def numeric_kind(param: Any) -> type | None:
    """``int`` or ``float`` for a numeric option or argument (``X | None`` included)."""
    import typing

    desc = getattr(param, "type_descriptor", None)
    if desc is None:
        return None
    args = [a for a in typing.get_args(desc.annotation) if a is not type(None)]
    t = args[0] if len(args) == 1 else desc.annotation
    return t if t in (int, float) else None


def bound_commands(group: Any, path: tuple[str, ...] = ()) -> None:
    """Give every numeric option of ``group``'s leaf commands its range: in the help, and
    checked before the command body runs. A numeric option without one is a bug (the
    test suite lists them)."""
    for name, cmd in getattr(group, "commands", {}).items():
        if hasattr(cmd, "commands"):
            bound_commands(cmd, (*path, name))
            continue
        checks: dict[str, tuple[str, Range]] = {}
        for p in cmd.params:
            kind = numeric_kind(p)
            if kind is None or p.param_type_name != "option":
                continue
            flag = max(p.opts, key=len)
            r = range_of(" ".join((*path, name)), flag, kind)
            if r is not None and p.name:
                checks[p.name] = (_label(p.opts), r)
                p.help = f"{p.help or ''} {r.describe()}".strip()
        if checks and cmd.callback is not None:
            cmd.callback = _checked(cmd.callback, checks)


def _label(opts: list[str]) -> str:
    """The flag an error names: the longest, or for a generated ``--planner.radius, --radius``
    the bare name (the spelling of the docs)."""
    if any("." in o for o in opts) and len(opts) > 1:
        return min((o for o in opts if o.startswith("--")), key=len)
    return max(opts, key=len)


def _checked(fn: Callable[..., Any], checks: dict[str, tuple[str, Range]]) -> Callable[..., Any]:
    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        for key, (flag, r) in checks.items():
            value = kwargs.get(key)
            if isinstance(value, int | float) and not isinstance(value, bool):
                r.check(value, flag)
        return fn(*args, **kwargs)

    return wrapper
