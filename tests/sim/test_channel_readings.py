"""Independent random streams and the paper's open channel readings as named options
(issue 12): downlink, schedule, senders, mode, the uplink event log, and the documented
limits of C, S and D."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from bench.cli import main
from bench.compose import simulate
from instances.generate import config_for, generate
from instances.streams import Domain, stream
from sim.channel import ChannelConfig, generate_trace, p_success, parse_channel_spec
from sim.config import SimConfig
from sim.trace import DrawnTrace, UplinkGate

# ---------------------------------------------------------------- streams


def test_domains_give_different_streams() -> None:
    first = {d: stream(7, d).integers(2**62) for d in Domain}
    assert len(set(first.values())) == len(Domain)


def test_instance_domains_are_the_old_spawned_children() -> None:
    """The shipped instance sets stay valid: LAYOUT/TASKS/FLEET = SeedSequence(seed).spawn(3)."""
    old = np.random.SeedSequence(11).spawn(3)
    for child, d in zip(old, (Domain.LAYOUT, Domain.TASKS, Domain.FLEET), strict=True):
        assert np.random.default_rng(child).integers(2**62) == stream(11, d).integers(2**62)


def _uplinks(events: list[dict[str, object]]) -> dict[tuple[object, object], object]:
    return {(e["t"], e["agv"]): e["ok"] for e in events if e["event"] == "uplink"}


SPEC = "C=2,S=1,D=2,sigma=0.1"


def test_instance_seed_does_not_change_the_channel() -> None:
    """senders=all: with the same episode seed and K, two instances with different instance
    seeds see the same uplink outcomes slot by slot, and they are the trace of the episode
    seed's CHANNEL stream."""
    cfg = SimConfig(mrta="greedy", channel=SPEC, record_events=True)
    runs = []
    for inst_seed in (0, 1):
        inst = generate(config_for("small", agents=3, seed=inst_seed))
        res = simulate(inst, cfg, seed=5)
        runs.append((_uplinks(res.events or []), res.metrics["slots"]))
    (a, na), (b, nb) = runs
    common = min(na, nb)
    assert {k: v for k, v in a.items() if k[0] < common} == {  # type: ignore[operator]
        k: v
        for k, v in b.items()
        if k[0] < common  # type: ignore[operator]
    }
    trace = generate_trace(parse_channel_spec(SPEC), 3, 5001, stream(5, Domain.CHANNEL))
    for (t, k), ok in a.items():
        assert trace.tx[t, k] and trace.ok[t, k] == ok  # type: ignore[index]
    assert len(a) == int(trace.tx[:na].sum())  # type: ignore[index]


# ---------------------------------------------------------------- readings


def test_spec_accepts_every_reading_and_round_trips() -> None:
    cfg = parse_channel_spec("C=1,S=1,D=25,downlink=all,schedule=fixed,senders=busy")
    assert (cfg.downlink, cfg.schedule, cfg.senders, cfg.mode) == (
        "all",
        "fixed",
        "busy",
        "contention",
    )
    assert parse_channel_spec(cfg.spec()) == cfg
    assert parse_channel_spec("C=60,downlink=uplink-ok").downlink == "uplink_ok"
    assert parse_channel_spec("C=3,access=periodic").schedule == "fixed"
    assert parse_channel_spec("mode=tdma,D=25").interval == 25
    assert SimConfig(downlink="uplink-ok").downlink == "uplink_ok"
    assert SimConfig(channel="C=4,downlink=uplink-ok").downlink == "uplink_ok"


def test_generation_cost_does_not_grow_with_c() -> None:
    """At the limit C = 10000 a trace is made by sorting the copies, not by C bins per slot
    (the bincount and the sort give the same counts)."""
    cfg = ChannelConfig(10_000, 20, 1)
    ok = generate_trace(cfg, 50, 300, np.random.default_rng(0)).ok
    assert ok.mean() > 0.99  # 50 AGVs x 20 copies on 10000 channels: nearly always free


def test_tdma_and_silent() -> None:
    tdma = generate_trace(parse_channel_spec("mode=tdma,D=4"), 6, 40, np.random.default_rng(0))
    assert np.array_equal(tdma.ok, tdma.tx)
    assert (tdma.ok.sum(axis=0) == 10).all()  # every AGV exactly once every 4 slots
    for t in range(40):
        assert tdma.ok[t].tolist() == [(t + k) % 4 == 0 for k in range(6)]
    lossy = generate_trace(parse_channel_spec("mode=tdma,D=1,S=2,C=2,sigma=0.5"), 4, 4000,
                           np.random.default_rng(1))  # fmt: skip
    assert abs(lossy.ok.mean() - 0.75) < 0.03
    assert p_success(parse_channel_spec("mode=tdma,D=1,S=2,C=2,sigma=0.5"), 4) == 0.75
    silent = generate_trace(parse_channel_spec("mode=silent"), 5, 30, np.random.default_rng(0))
    assert not silent.ok.any() and not silent.tx.any()  # type: ignore[union-attr]
    assert p_success(parse_channel_spec("mode=silent"), 5) == 0.0


@pytest.mark.parametrize(
    "spec", ["C=3,S=2,D=2,sigma=0.2", "C=5,S=1,D=1", "C=4,S=2,D=3,schedule=fixed"]
)
def test_busy_draws_resolve_like_the_trace(spec: str) -> None:
    """With every AGV active the re-resolution equals the trace; an AGV alone in its slot is
    received unless all its copies are erased; a silent AGV is never received."""
    cfg = parse_channel_spec(spec + ",senders=busy")
    tr = generate_trace(cfg, 8, 5000, np.random.default_rng(3))  # several chunks
    assert isinstance(tr, DrawnTrace)
    everyone = np.ones(8, dtype=bool)
    for t in range(0, 5000, 7):
        assert np.array_equal(tr.uplink_among(t, everyone), tr.ok[t])
        alone = np.zeros(8, dtype=bool)
        alone[t % 8] = True
        got = tr.uplink_among(t, alone)
        assert not got[~alone].any()
        if cfg.sigma == 0:
            assert got[t % 8] == tr.tx[t, t % 8]  # type: ignore[index]


def test_gate_logs_attempts_and_silences_idle_agvs() -> None:
    cfg = parse_channel_spec("C=1,S=1,D=1,senders=busy")
    tr = generate_trace(cfg, 3, 10, np.random.default_rng(0))
    assert not tr.ok.any()  # three on one channel every slot: all collide
    log: list[dict[str, object]] = []
    gate = UplinkGate(tr, busy_only=True, log=log)
    gate.set_senders(np.array([True, False, False]))
    assert gate.uplink(0).tolist() == [True, False, False]  # alone on the channel
    gate.set_senders(np.array([True, True, False]))
    assert gate.uplink(1).tolist() == [False, False, False]
    assert log == [
        {"t": 0, "event": "uplink", "agv": 0, "ok": True},
        {"t": 1, "event": "uplink", "agv": 0, "ok": False},
        {"t": 1, "event": "uplink", "agv": 1, "ok": False},
    ]


# ---------------------------------------------------------------- CLI


@pytest.mark.parametrize(
    "spec",
    ["C=1,S=1,D=25,downlink=all,schedule=fixed,senders=busy", "mode=tdma,D=25", "mode=silent"],
)
def test_simulate_runs_each_reading(
    spec: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    ev = tmp_path / "ev.jsonl"
    code = main(["simulate", "gen:small,agents=3", "--mrta", "greedy", "--channel", spec,
                 "--json", "--events", str(ev)])  # fmt: skip
    out, _ = capsys.readouterr()
    assert code == 0 and json.loads(out)["makespan"] > 0
    ups = [e for e in map(json.loads, ev.read_text().splitlines()) if e["event"] == "uplink"]
    assert set(ups[0]) == {"t", "event", "agv", "ok"} if ups else spec == "mode=silent"


@pytest.mark.parametrize("spec", ["C=99999999999999999999", "C=1000000,S=2", "C=100000"])
def test_simulate_refuses_huge_channels_in_one_line(
    spec: str, capsys: pytest.CaptureFixture[str]
) -> None:
    code = main(["simulate", "gen:small,agents=3", "--mrta", "greedy", "--channel", spec])
    _, err = capsys.readouterr()
    assert code == 2 and err.count("\n") == 1 and "channels" in err
