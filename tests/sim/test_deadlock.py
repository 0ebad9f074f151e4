"""A deadlock ends at once (issue 28): a standstill whose whole state (floor, goals, the
scheme's ``decision_state``) repeats an earlier slot's ends the episode there, failed, with
the reason; and the rule never fires while the episode would still progress."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from bench.compose import GuardedPolicy, simulate
from bench.plugins import PluginError
from heuristics.policies import CommPolicy, LocalPolicy, UncontrolledPolicy
from instances.generate import config_for, generate
from instances.io import load_instance
from sim.config import SimConfig
from sim.episode import EpisodeResult, EpisodeRun, Repeats, stall_window
from sim.floor import Floor, Grid
from sim.protocols import Goal
from sim.trace import ArrayTrace, IdealTrace, UplinkGate

W, H = 5, 3
GRID = Grid(W, H, [True] * (W * H))
IDLE = Goal(frozenset(), -1, None, False)
# the two standstills of tests/heuristics/test_strict.py: a direct swap, and a crossing
# held by an idle AGV (AGV 3 idles in cell 7)
CASES = {
    "swap": ([6, 7], [7, 6]),
    "three_way_blocked": ([5, 9, 2, 7], [9, 5, 12, -1]),
}
TIMING = ("runtime_s", "planner_cpu_s", "assign_cpu_s")


def make(scheme: str, k: int, cfg: SimConfig) -> Any:
    if scheme == "uncontrolled":
        return UncontrolledPolicy(GRID, cfg, k)
    if scheme == "local":
        return LocalPolicy(GRID, cfg, k)
    return CommPolicy(GRID, cfg, k, IdealTrace(k))


def drive(scheme: str, case: str, slots: int) -> tuple[int | None, list[list[int]], int]:
    """Floor and scheme as an episode drives them, goals fixed (an AGV at its target
    idles): the slot the state first repeats at (None: never), the cells per slot and
    the window of the config."""
    starts, targets = CASES[case]
    cfg = SimConfig(scheme=scheme, physics="strict")  # type: ignore[arg-type]
    floor = Floor(GRID, starts, 3, 0, 3, np.random.default_rng(1), 0, physics="strict")
    policy = make(scheme, len(starts), cfg)
    goals = [Goal(frozenset({c} if c >= 0 else ()), i, None, False) for i, c in enumerate(targets)]
    watch, hit, cells = Repeats(), None, []
    for t in range(slots):
        live = [g if floor.pos[k] not in g.cells else IDLE for k, g in enumerate(goals)]
        cells.append(list(floor.pos))
        first = watch.check(t, tuple(floor.pos), floor, live, policy.decision_state)
        if first is not None and hit is None:
            hit = t
        floor.step(policy.decide(t, floor, live))
    return hit, cells, stall_window(cfg)


@pytest.mark.parametrize("scheme", ["uncontrolled", "local", "comm"])
@pytest.mark.parametrize("case", sorted(CASES))
def test_a_direct_swap_and_a_held_crossing_end_at_once(scheme: str, case: str) -> None:
    hit, cells, window = drive(scheme, case, 700)
    # at once: after the scheme's longest timer (a crowd remembered for local_memory = 48
    # slots), not after the window of 524 slots
    assert hit is not None and hit < 100 < window
    assert all(c == cells[hit] for c in cells[hit:])  # and indeed nothing moves after it


def test_the_frozen_strict_room_episode_ends_at_once() -> None:
    """The issue's episode: nothing moves after slot 136; a release comes at 179 and a
    station starts a job at 212 (its ready time sets a goal's deadline bound), after which
    the state repeats with period 6. Before: the window rule ended it at slot 703."""
    inst = load_instance("instances/sets/maps/room-32-32-4-s0-k10.json")
    res = simulate(inst, SimConfig(physics="strict", scheme="comm"), 0)
    assert res.metrics["failed"] and res.metrics["tasks_done"] == 10
    assert res.stop_reason is not None and res.stop_reason.startswith("deadlock")
    assert "repeat" in res.stop_reason and res.metrics["slots"] <= 226


def test_a_lossy_channel_gives_no_state_and_keeps_the_window() -> None:
    cfg = SimConfig(scheme="comm", physics="strict")
    ok = np.random.default_rng(0).random((50, 2)) < 0.5
    floor = Floor(GRID, [6, 7], 3, 0, 3, np.random.default_rng(1), 0, physics="strict")
    goals = [Goal(frozenset({7}), 0, None, False), Goal(frozenset({6}), 1, None, False)]
    lossy = CommPolicy(GRID, cfg, 2, UplinkGate(ArrayTrace(ok)))
    assert lossy.decision_state(0, floor, goals) is None
    ideal = CommPolicy(GRID, cfg, 2, UplinkGate(IdealTrace(2), busy_only=True))
    assert ideal.decision_state(0, floor, goals) is not None


class Unhashable:
    def decide(self, t: int, floor: Any, goals: list[Goal]) -> list[int]:
        return list(floor.pos)

    def stats(self) -> dict[str, float | int | None]:
        return {}

    def decision_state(self, t: int, floor: Any, goals: list[Goal]) -> Any:
        return [t]


def test_a_plugins_state_is_optional_and_guarded() -> None:
    floor = Floor(GRID, [6, 7], 3, 0, 3, np.random.default_rng(1), 0, physics="strict")
    plain = GuardedPolicy("p:x", UncontrolledPolicy(GRID, SimConfig(), 2))
    assert plain.decision_state is not None  # the inner scheme's own
    bad = GuardedPolicy("p:y", Unhashable())
    assert bad.decision_state is not None
    with pytest.raises(PluginError, match="not a hashable state"):
        bad.decision_state(0, floor, [IDLE, IDLE])


def _episode(inst: Any, cfg: SimConfig, seed: int, repeats: bool) -> EpisodeResult:
    if repeats:
        return simulate(inst, cfg, seed)
    with pytest.MonkeyPatch.context() as mp:  # the window rule alone (before issue 28)
        mp.setattr(EpisodeRun, "_repeated", lambda self, goals: None)
        return simulate(inst, cfg, seed)


@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    seed=st.integers(0, 10_000),
    agents=st.integers(4, 9),
    scheme=st.sampled_from(["uncontrolled", "local", "comm"]),
    physics=st.sampled_from(["strict", "strict", "paper"]),  # strict deadlocks more often
    delay=st.integers(0, 3),
    extra=st.sampled_from(
        [
            {},
            {"downlink": "all"},
            {"channel": "model=ideal,senders=busy"},
            {"local_memory": 0},
            {"fallback": "local", "stale_after": 2},
            {"collision_jitter": 0},  # failed moves and freezes repeat exactly
        ]
    ),
)
def test_the_rule_fires_only_when_nothing_would_ever_move_again(
    seed: int, agents: int, scheme: str, physics: str, delay: int, extra: dict[str, Any]
) -> None:
    """Against the window rule alone: an episode the new rule does not end gives the same
    result; one it ends at slot T moves no AGV and completes no task after T in the run
    the window ends (it never ends before the window rule or the cap would)."""
    assume(physics == "paper" or "fallback" not in extra)  # the fallback is paper physics'
    inst = generate(config_for("small", agents=agents, width=8, height=8, seed=seed))
    cfg = SimConfig(
        physics=physics,  # type: ignore[arg-type]
        scheme=scheme,  # type: ignore[arg-type]
        mrta="greedy",
        collision_delay=delay,
        slot_cap=1200,
        record_events=True,
        **extra,
    )
    new, old = _episode(inst, cfg, seed, True), _episode(inst, cfg, seed, False)
    fired = new.stop_reason is not None and "repeat" in new.stop_reason
    if not fired:
        for m in (new.metrics, old.metrics):
            for k in TIMING:
                m.pop(k, None)
        assert new.metrics == old.metrics and new.stop_reason == old.stop_reason
        return
    end = new.metrics["slots"]
    assert new.metrics["failed"] and old.metrics["failed"] and end <= old.metrics["slots"]
    assert old.metrics["tasks_done"] == new.metrics["tasks_done"]
    assert old.positions is not None and new.positions is not None
    assert (old.positions[end:] == old.positions[end]).all()  # nothing moved after it
    assert (old.positions[: end + 1] == new.positions).all()  # the same episode until then
