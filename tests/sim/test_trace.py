"""Reception traces (sim/trace.py): the ideal and recorded traces, the past-end rules, the
independent-error trace, generated contention traces and the uplink gate."""

from __future__ import annotations

import numpy as np
import pytest

from sim.channel import ChannelConfig, p_success, parse_channel_spec
from sim.trace import ArrayTrace, IdealTrace, UplinkGate, generate_trace, independent_error_trace


def _rng(seed: int = 0) -> np.random.Generator:
    return np.random.default_rng(seed)


def test_ideal_trace_receives_everything() -> None:
    tr = IdealTrace(3)
    assert tr.uplink(0).tolist() == [True] * 3 and tr.uplink(10**6).all()


@pytest.mark.parametrize(("rule", "row2"), [("wrap", [True, False]), ("lost", [False, False])])
def test_array_trace_past_end(rule: str, row2: list[bool]) -> None:
    ok = np.array([[True, False], [False, True]])
    tr = ArrayTrace(ok, past_end=rule)  # type: ignore[arg-type]
    assert tr.n_agents == 2 and tr.n_slots == 2
    assert tr.uplink(1).tolist() == [False, True] and tr.uplink(2).tolist() == row2


def test_array_trace_error_rule_and_bad_arrays() -> None:
    tr = ArrayTrace(np.ones((1, 2), dtype=bool), past_end="error")
    with pytest.raises(IndexError, match="1 slots"):
        tr.uplink(1)
    with pytest.raises(ValueError, match="2-D bool"):
        ArrayTrace(np.ones((2, 2), dtype=int))
    with pytest.raises(ValueError, match="no slots"):
        ArrayTrace(np.ones((0, 2), dtype=bool))
    assert not tr.ok.flags.writeable  # a trace cannot be changed behind the simulator's back


def test_independent_error_rate_is_one_minus_sigma_to_the_s() -> None:
    tr = independent_error_trace(50, 4000, 0.3, 2, _rng())
    assert tr.ok.mean() == pytest.approx(1 - 0.3**2, abs=0.01)
    assert (
        independent_error_trace(4, 10, 0.3, 2, _rng(5)).ok
        == (independent_error_trace(4, 10, 0.3, 2, _rng(5)).ok)
    ).all()
    with pytest.raises(ValueError, match="sigma"):
        independent_error_trace(2, 2, 1.5, 1, _rng())


def test_generated_trace_matches_the_closed_form_and_is_prefix_consistent() -> None:
    cfg = parse_channel_spec("C=4,S=2,D=2")
    long = generate_trace(cfg, 10, 20_000, _rng(1))
    assert long.ok.mean() == pytest.approx(p_success(cfg, 10), abs=0.01)
    assert not (long.ok & ~long.tx).any()  # received implies transmitted
    short = generate_trace(cfg, 10, 500, _rng(1))
    assert (short.ok == long.ok[:500]).all()


def test_tdma_never_collides() -> None:
    cfg = parse_channel_spec("C=1,S=1,D=4,mode=tdma")
    tr = generate_trace(cfg, 4, 400, _rng())
    assert (tr.ok.sum(axis=1) == 1).all()  # one sender per slot, always received


def test_gate_logs_attempts_and_busy_only_silences_idle_agvs() -> None:
    ok = np.array([[True, True, False]])
    log: list[dict[str, object]] = []
    gate = UplinkGate(ArrayTrace(ok), log=log)
    assert gate.uplink(0).tolist() == [True, True, False] and gate.n_agents == 3
    assert [e["agv"] for e in log] == [0, 1] and all(e["ok"] for e in log)
    busy = UplinkGate(ArrayTrace(ok), busy_only=True)
    busy.set_senders(np.array([False, True, True]))
    assert busy.uplink(0).tolist() == [False, True, False]


def test_busy_senders_resolve_collisions_among_the_busy_only() -> None:
    # two AGVs on one channel always collide; with one of them idle the other gets through
    cfg = ChannelConfig(channels=1, select=1, interval=1, senders="busy")
    tr = generate_trace(cfg, 2, 50, _rng())
    assert not tr.ok.any()
    gate = UplinkGate(tr, busy_only=True)
    gate.set_senders(np.array([True, False]))
    assert gate.uplink(3).tolist() == [True, False]
