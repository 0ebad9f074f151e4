"""The hostile plugin module (functions, assigners, schemes and channels that misbehave) that
tests/bench/test_plugin_faults.py and tests/hostile_campaign.py write beside the user's files
as ``hostile_plug.py``: one source for both."""

import numpy as np


def ret42(inst, params, rng):
    return 42


def retnone(inst, params, rng):
    return None


def retstr(inst, params, rng):
    return "plan"


def raises(inst, params, rng):
    raise KeyError("boom")


def exits(inst, params, rng):
    raise SystemExit(3)


def recurses(inst, params, rng):
    return recurses(inst, params, rng)


def memory(inst, params, rng):
    raise MemoryError


def _greedy_with(inst, stats):
    from dataclasses import replace

    from instances.greedy import solve_greedy

    return replace(solve_greedy(inst), stats=stats)


def dict_stats(inst, params, rng):
    """A plain dict as statistics: converted (instances.statistics.Statistics.of)."""
    return _greedy_with(inst, {"tries": 3, "stopped_by": "budget", "lb_guess": 7, "note": None})


def list_stats(inst, params, rng):
    """A dict whose value is no JSON scalar: the plugin's one-line error."""
    return _greedy_with(inst, {"history": [1.0, 2.0]})


def wrong_stats(inst, params, rng):
    """A common field of the wrong type."""
    return _greedy_with(inst, {"iterations": "many"})


class NoneAssigner:
    def assign(self, inst, request, rng):
        return None


class SleepyAssigner:
    """A first call that cannot be stopped (as the SA kernels' first compile)."""

    def assign(self, inst, request, rng):
        import time

        time.sleep(60)
        return None


class ListAssigner:
    def assign(self, inst, request, rng):
        return [[0, 1], [2, 3]]


class RaisingAssigner:
    def assign(self, inst, request, rng):
        raise ZeroDivisionError("assigner")


def scheme42(inst, grid, config, trace):
    return 42


class FloatMoves:
    def decide(self, t, floor, goals):
        return [1.7] * len(goals)

    def stats(self):
        return {}


class ShortMoves:
    def decide(self, t, floor, goals):
        return []

    def stats(self):
        return {}


class FarMoves:
    def decide(self, t, floor, goals):
        return [10**12] * len(goals)

    def stats(self):
        return {}


class BadStats:
    def decide(self, t, floor, goals):
        return list(floor.pos)

    def stats(self):
        return 42


def float_moves(inst, grid, config, trace):
    return FloatMoves()


def short_moves(inst, grid, config, trace):
    return ShortMoves()


def far_moves(inst, grid, config, trace):
    return FarMoves()


def bad_stats(inst, grid, config, trace):
    return BadStats()


class WrongShape:
    def trace(self, n_agents, n_slots, rng):
        from sim.trace import ArrayTrace

        return ArrayTrace(np.ones((n_slots, n_agents + 3), dtype=bool))


class TraceRaises:
    def trace(self, n_agents, n_slots, rng):
        raise RuntimeError("no radio")


class TraceNone:
    def trace(self, n_agents, n_slots, rng):
        return None


NOT_CALLABLE = 42


# ---- plugins that exit (sys.exit) or raise a BaseException that is not a real signal
class Boom(BaseException):
    """A plugin's own BaseException subclass."""


def exits_quietly(inst, params, rng):
    raise SystemExit


def interrupts(inst, params, rng):
    raise KeyboardInterrupt


def booms(inst, params, rng):
    raise Boom("custom")


def sleeps(inst, params, rng):
    """Waits (for a real signal): writes ``sleeping`` in the working directory first."""
    import time
    from pathlib import Path

    Path("sleeping").write_text("yes")
    time.sleep(600)


class ExitingAssigner:
    def assign(self, inst, request, rng):
        raise SystemExit(4)


def exits_making_scheme(inst, grid, config, trace):
    raise SystemExit(5)


class ExitingMoves:
    def decide(self, t, floor, goals):
        raise SystemExit(6)

    def stats(self):
        return {}


def exiting_moves(inst, grid, config, trace):
    return ExitingMoves()


class ExitingStats(ExitingMoves):
    def decide(self, t, floor, goals):
        return list(floor.pos)

    def stats(self):
        raise SystemExit(7)


def exiting_stats(inst, grid, config, trace):
    return ExitingStats()


class BadPerAgent(ExitingStats):
    def stats(self):
        return {"mine": 1}

    def per_agent(self):
        return 42


def bad_per_agent(inst, grid, config, trace):
    return BadPerAgent()


class TraceExits:
    def trace(self, n_agents, n_slots, rng):
        raise SystemExit(8)


class ChannelExitsOnInit:
    def __init__(self):
        raise SystemExit(9)

    def trace(self, n_agents, n_slots, rng):
        return None


def mapd_exits(problem, starts, seed):
    raise SystemExit(10)


# ---- MAPD controllers (agvbench mapd --method) that misbehave
class _Mapd:
    def __init__(self, decide):
        self._decide = decide

    def decide(self, view):
        return self._decide(view)

    def stats(self):
        return {}


def mapd_junk(problem, starts, seed):
    return _Mapd(lambda view: 42)


def mapd_far(problem, starts, seed):
    return _Mapd(lambda view: ({}, [10**12] * len(view.pos)))


def mapd_bad_assign(problem, starts, seed):
    return _Mapd(lambda view: ({999: 0}, list(view.pos)))


class _MapdBadStats(_Mapd):
    def stats(self):
        return 42


def mapd_bad_stats(problem, starts, seed):
    return _MapdBadStats(lambda view: ({}, list(view.pos)))
