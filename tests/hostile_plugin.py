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
