"""The paper's fallback (``fallback=local``): with a stale or missing map the comm scheme
reverts to the local scheme's reasoning and safety rules, and stale routes are uncertain in
its conflict check. The default (``fallback=none``) is the comm scheme as before."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bench.compose import simulate
from instances.errors import InputError
from instances.generate import config_for, generate
from instances.model import Instance
from sim.channel import parse_channel_spec
from sim.config import SimConfig
from sim.episode import EpisodeResult
from sim.trace import ArrayTrace
from tests.sim.invariants import check_invariants
from tests.strategies import small_instances


def _cfg(**kw: Any) -> SimConfig:
    return SimConfig(**{"mrta": "greedy", "record_events": True, **kw})


def _same(a: EpisodeResult, b: EpisodeResult) -> bool:
    """Identical trajectories: every AGV in the same cell at every slot, same events."""
    assert a.positions is not None and b.positions is not None
    return a.positions.shape == b.positions.shape and bool((a.positions == b.positions).all())


def _every(n: int, slots: int, agents: int) -> ArrayTrace:
    """Every AGV's uplink gets through in the slots t with t % n == 0 (and only then)."""
    ok = np.zeros((slots, agents), dtype=bool)
    ok[::n] = True
    return ArrayTrace(ok)


@pytest.fixture(scope="module")
def paper16() -> Instance:
    return generate(config_for("paper", agents=16, seed=2, lines=16, batches=2))


def test_no_map_ever_is_the_local_scheme(paper16: Instance) -> None:
    """The unit case: no map ever arrives (the silent channel), and comm with the fallback
    moves exactly as the local scheme: same cells at every slot, same yields and safety
    stays. Without the fallback it does not (no safety stay)."""
    local = simulate(paper16, _cfg(scheme="local"), 3)
    fb = simulate(paper16, _cfg(scheme="comm", channel="model=silent,fallback=local"), 3)
    plain = simulate(paper16, _cfg(scheme="comm", channel="model=silent"), 3)
    assert _same(local, fb)
    for name in ("makespan", "collisions", "yields", "safety_slots", "replans", "waits"):
        assert fb.metrics[name] == local.metrics[name], name
    assert fb.metrics["safety_slots"] > 0 and fb.metrics["mean_info_age"] is None
    assert "safety_slots" not in plain.metrics and not _same(local, plain)
    check_invariants(paper16, fb)


@settings(max_examples=12, deadline=None)
@given(
    inst=small_instances(max_agents=4, max_tasks=8),
    seed=st.integers(0, 50),
    radius=st.integers(0, 3),
    stay=st.integers(0, 3),
    memory=st.sampled_from([0, 48]),
)
def test_lost_uplinks_make_comm_local(
    inst: Instance, seed: int, radius: int, stay: int, memory: int
) -> None:
    """Property: whatever the sensing radius, safety stay and memory, comm with the
    fallback over a trace on which every uplink is lost moves as the local scheme."""
    fields = {"radius": radius, "safety_stay": stay, "local_memory": memory, "slot_cap": 400}
    local = simulate(inst, _cfg(scheme="local", **fields), seed)
    lost = ArrayTrace(np.zeros((401, inst.n_agents), dtype=bool))
    fb = simulate(inst, _cfg(scheme="comm", fallback="local", **fields), seed, trace=lost)
    assert _same(local, fb)
    assert fb.metrics["safety_slots"] == local.metrics["safety_slots"]


@settings(max_examples=8, deadline=None)
@given(inst=small_instances(max_agents=4, max_tasks=8), seed=st.integers(0, 50))
def test_fresh_maps_never_trigger_the_fallback(inst: Instance, seed: int) -> None:
    """Property: with an ideal channel every map and route is this slot's, never stale,
    so the fallback changes nothing (and no AGV makes a safety stay)."""
    plain = simulate(inst, _cfg(scheme="comm", slot_cap=400), seed)
    fb = simulate(inst, _cfg(scheme="comm", fallback="local", slot_cap=400), seed)
    assert _same(plain, fb) and fb.metrics["safety_slots"] == 0


@pytest.mark.parametrize("gap", [2, 3])
def test_staleness_threshold(paper16: Instance, gap: int) -> None:
    """Uplinks every ``gap`` slots: at the conflict check maps and routes are at most
    gap - 1 slots old (0 in the slots of an update). With
    ``stale_after >= gap - 1`` nothing is stale and the fallback is a no-op; with
    ``stale_after = 0`` AGVs fall back between the updates (safety stays happen)."""
    trace = _every(gap, 6000, paper16.n_agents)
    plain = simulate(paper16, _cfg(scheme="comm"), 1, trace=trace)
    lax = _cfg(scheme="comm", fallback="local", stale_after=gap - 1)
    never = simulate(paper16, lax, 1, trace=trace)
    assert _same(plain, never) and never.metrics["safety_slots"] == 0
    eager = simulate(paper16, _cfg(scheme="comm", fallback="local"), 1, trace=trace)
    assert eager.metrics["safety_slots"] > 0 and not _same(plain, eager)
    check_invariants(paper16, eager)


def test_channel_spec_sets_the_fallback() -> None:
    chan = parse_channel_spec("C=1,S=1,D=25,fallback=local,stale_after=3")
    assert (chan.fallback, chan.stale_after) == ("local", 3)
    assert parse_channel_spec(chan.spec()) == chan
    assert chan.flat() == {"C": 1, "D": 25, "S": 1, "fallback": "local", "stale_after": 3}
    cfg = SimConfig(scheme="comm", channel="C=1,S=1,D=25,fallback=local,stale_after=3")
    assert (cfg.fallback, cfg.stale_after) == ("local", 3)
    assert SimConfig(scheme="comm", channel={"mode": "silent", "fallback": "local"}).fallback == (
        "local"
    )
    # the default spec string and the default config are as before
    assert "fallback" not in parse_channel_spec("C=60,S=2,D=2").spec()
    assert SimConfig(scheme="comm", channel="C=60").fallback == "none"


@pytest.mark.parametrize(
    ("spec", "field"),
    [
        ("C=1,fallback=remote", "fallback"),
        ("C=1,fallback=local,stale_after=-1", "stale_after"),
        ("C=1,stale_after=x", "stale_after"),
        ("C=1,stale_after=10001", "stale_after"),
    ],
)
def test_bad_fallback_values_name_their_field(spec: str, field: str) -> None:
    with pytest.raises(InputError) as e:
        parse_channel_spec(spec)
    assert e.value.field == field


def test_fallback_conflicts_are_errors() -> None:
    with pytest.raises(ValueError, match="fallback: the channel spec says local"):
        SimConfig(scheme="comm", channel="C=1,fallback=local", fallback="none")
    with pytest.raises(ValueError, match="paper physics only"):
        SimConfig(scheme="comm", physics="strict", fallback="local")
