"""Episode limits (issue 28): the default slot cap scales with the instance, an episode in
which nothing can move any more ends at once as a deadlock (failed, with the reason), and
a wall-clock limit cuts an episode and says so; long episodes report progress."""

from __future__ import annotations

import time
from typing import Any

import pytest

from bench.compose import simulate
from instances.generate import config_for, generate
from instances.model import Instance
from sim import episode
from sim.config import SimConfig
from sim.episode import start_run
from sim.production import GreedyAssigner
from sim.protocols import Goal


@pytest.fixture(scope="module")
def paper() -> Instance:
    return generate(config_for("paper", agents=5, seed=0))


class Stay:
    """A scheme whose AGVs never move: nothing ever progresses."""

    def decide(self, t: int, floor: Any, goals: list[Goal]) -> list[int]:
        return list(floor.pos)

    def stats(self) -> dict[str, float | int | None]:
        return {}


def test_the_default_slot_cap_scales_with_the_instance(paper: Instance) -> None:
    from sim.config import scaled_slot_cap  # imported here: the module runs on afbf0a9 too

    assert SimConfig().cap_for(paper) == 5000 == scaled_slot_cap(paper)  # the paper's: as before
    big = generate(config_for("paper", agents=20, lines=1000, seed=0))  # 4000 tasks
    assert SimConfig().cap_for(big) >= 20 * big.n_tasks > 5000
    assert SimConfig(slot_cap=5000).cap_for(big) == 5000  # given: as is
    assert SimConfig(slot_cap=123).cap_for(paper) == 123


def test_a_standstill_ends_as_a_deadlock_with_its_reason(paper: Instance) -> None:
    from sim.episode import stall_window

    cfg = SimConfig(scheme="local", mrta="greedy")
    run = start_run(paper, cfg, 0, GreedyAssigner())
    res = run.run(Stay())
    last_release = max(b.release for b in paper.batches)
    assert res.metrics["failed"] and res.metrics["tasks_done"] == 0
    assert res.stop_reason is not None and res.stop_reason.startswith("deadlock")
    assert run.t <= last_release + stall_window(cfg) + 1 < 5000  # not run to the cap


def test_a_slot_cap_failure_names_the_cap(paper: Instance) -> None:
    res = simulate(paper, SimConfig(scheme="local", mrta="greedy", slot_cap=50), 0)
    assert res.metrics["failed"] and res.stop_reason == "slot cap 50 reached"
    ok = simulate(paper, SimConfig(scheme="local", mrta="greedy"), 0)
    assert not ok.metrics["failed"] and ok.stop_reason is None


def test_a_wall_clock_limit_cuts_the_episode_and_says_so(paper: Instance) -> None:
    res = simulate(paper, SimConfig(scheme="local", mrta="greedy"), 0, time_limit=1e-9)
    assert res.metrics["failed"] and res.metrics["slots"] == 1  # checked after every slot
    assert res.stop_reason is not None and "wall-clock limit" in res.stop_reason


def test_the_wall_clock_limit_counts_from_the_given_start(paper: Instance) -> None:
    """``started``: the command's start (simulate's ``--time-limit`` is the command's cap, its
    start-up included); a start 60 s ago leaves a 30 s limit spent before the first slot."""
    cfg = SimConfig(scheme="local", mrta="greedy")
    res = simulate(paper, cfg, 0, time_limit=30.0, started=time.perf_counter() - 60.0)
    assert res.metrics["failed"] and res.metrics["slots"] == 1
    assert res.stop_reason == "wall-clock limit of 30 s at slot 1"
    assert not simulate(paper, cfg, 0, time_limit=3600.0).metrics["failed"]


def test_long_episodes_report_progress(paper: Instance, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(episode, "PROGRESS_S", 0.0)
    seen: list[int] = []
    simulate(
        paper,
        SimConfig(scheme="local", mrta="greedy", slot_cap=100),
        0,
        progress=lambda r: seen.append(r.t),
    )
    assert seen and all(t % 16 == 0 for t in seen) and seen == sorted(seen)
