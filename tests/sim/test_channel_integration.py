"""The channel end to end: the ``agvbench channel`` CLI, and traces replayed by the simulator.

The simulator tests need ``bench.compose.simulate`` (the simulator engineer's); they are
skipped while it does not exist.
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from bench.cli import main
from sim.channel import ChannelConfig, generate_trace, p_success, parse_channel_spec
from sim.trace import ArrayTrace
from sim.trace_io import load_trace, load_trace_with_meta

ROW_KEYS = {"agents", "channels", "select", "interval", "sigma", "p_success", "throughput"}


def _run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = main(["channel", *args])
    out, err = capsys.readouterr()
    return code, out, err


# ---------------------------------------------------------------- CLI


def test_analytic_json_rows(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(
        capsys, "analytic", "-C", "1", "-S", "1", "-D", "4", "-K", "1:3,10", "--json"
    )
    assert code == 0
    rows = json.loads(out)
    assert [r["agents"] for r in rows] == [1, 2, 3, 10]
    for r in rows:
        assert set(r) == ROW_KEYS
        k, p = r["agents"], 0.25
        assert r["throughput"] == pytest.approx(k * p * (1 - p) ** (k - 1))


def test_analytic_csv_and_plot(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    csv_path, png = tmp_path / "rows.csv", tmp_path / "fig4.png"
    code, _, _ = _run(
        capsys, "analytic", "-C", "60", "-S", "1,2", "-D", "2,4", "-K", "1:40:13",
        "--csv", str(csv_path), "--plot", str(png),
    )  # fmt: skip
    assert code == 0
    lines = csv_path.read_text().splitlines()
    assert set(lines[0].split(",")) == ROW_KEYS
    assert len(lines) == 1 + 2 * 2 * 4
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_montecarlo_json_has_stderr(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(
        capsys, "montecarlo", "-C", "10", "-S", "2", "-D", "2", "-K", "5,12",
        "--sigma", "0.1", "--slots", "20000", "--seed", "3", "--json",
    )  # fmt: skip
    assert code == 0
    rows = json.loads(out)
    assert len(rows) == 2
    for r in rows:
        assert ROW_KEYS | {"stderr"} <= set(r)
        exact = p_success(ChannelConfig(10, 2, 2, 0.1), r["agents"])
        assert abs(r["p_success"] - exact) <= 4 * r["stderr"]


def test_montecarlo_point_independent_of_grid(capsys: pytest.CaptureFixture[str]) -> None:
    base = ["montecarlo", "-C", "5", "-D", "2", "--slots", "2000", "--seed", "1", "--json"]
    _, alone, _ = _run(capsys, *base, "-K", "7")
    _, grid, _ = _run(capsys, *base, "-K", "3,7")
    assert json.loads(alone)[0] == json.loads(grid)[1]


@pytest.mark.parametrize("suffix", [".npz", ".csv"])
def test_trace_command_writes_loadable_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], suffix: str
) -> None:
    out = tmp_path / f"t{suffix}"
    args = ["-C", "6", "-S", "2", "-D", "3", "-K", "4", "--slots", "300", "--seed", "9"]
    code, _, _ = _run(capsys, "trace", *args, "-o", str(out))
    assert code == 0
    tr = load_trace(out, n_agents=4)
    expect = generate_trace(ChannelConfig(6, 2, 3), 4, 300, np.random.default_rng(9))
    assert np.array_equal(tr.ok, expect.ok)
    if suffix == ".npz":
        meta = load_trace_with_meta(out)[1]
        assert meta.seed == 9 and meta.channel == ChannelConfig(6, 2, 3).to_dict()


def test_inspect_summarises_and_checks(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "t.npz"
    _run(capsys, "trace", "-C", "3", "-K", "2", "--slots", "50", "--seed", "4", "-o", str(out))
    code, text, _ = _run(capsys, "inspect", str(out), "-K", "2", "--json")
    assert code == 0
    info = json.loads(text)
    assert (info["agents"], info["slots"], info["seed"]) == (2, 50, 4)
    assert info["uplink_rate"] == pytest.approx(load_trace(out).ok.mean())
    assert info["p_success"] == pytest.approx(p_success(ChannelConfig(3, 1, 2), 2))
    code, _, err = _run(capsys, "inspect", str(out), "-K", "3")
    assert code == 2 and "2 AGVs, the instance has 3" in err


@pytest.mark.parametrize("text", ["slot,agv\n0,0\n", "slot,agv,uplink_ok\n0,x,1\n", ""])
def test_inspect_bad_csv_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str
) -> None:
    p = tmp_path / "bad.csv"
    p.write_text(text)
    code, _, err = _run(capsys, "inspect", str(p))
    assert code == 2
    assert err.startswith("error: ") and err.count("\n") == 1


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["analytic", "-C", "2", "-S", "3"], "--select"),
        (["analytic", "-K", "x"], "--agents"),
        (["analytic", "--sigma", "1.5"], "--sigma"),
        (["montecarlo", "--slots", "1"], "--slots"),
        (["montecarlo", "--access", "poisson"], "--access"),
        (["trace", "-o", "t.txt"], "--output"),
        (["trace", "-o", "/nonexistent-dir/t.npz"], "--output"),
    ],
)
def test_bad_flags_exit_2_one_line(
    capsys: pytest.CaptureFixture[str], args: list[str], needle: str
) -> None:
    code, _, err = _run(capsys, *args)
    assert code == 2
    assert err.count("\n") == 1 and needle in err


# ---------------------------------------------------------------- simulator


class RecordingTrace:
    """Wraps a trace and records every ``uplink(slot)`` query and its answer."""

    def __init__(self, inner: ArrayTrace) -> None:
        self.inner = inner
        self.seen: dict[int, np.ndarray] = {}

    @property
    def n_agents(self) -> int:
        return self.inner.n_agents

    def uplink(self, slot: int) -> np.ndarray:
        out = self.inner.uplink(slot)
        self.seen[slot] = np.array(out, copy=True)
        return out


def _simulate() -> Any:
    from bench.compose import simulate

    return simulate


def _instance(k: int) -> Any:
    from instances.generate import config_for, generate

    return generate(config_for("small", agents=k, seed=0))


def _sim_config(**kw: Any) -> Any:
    from sim.config import SimConfig

    return SimConfig(**kw)


SPEC = "C=4,S=2,D=2,sigma=0.1"


def _rotated_greedy_plan(inst: Any) -> Any:
    """Another scheduler: the greedy plan with its task sequences handed to other AGVs."""
    from instances.greedy import solve_greedy
    from instances.plan import Plan

    plan = solve_greedy(inst).plan
    assert plan is not None
    seqs = list(plan.sequences)
    return Plan.of(tuple(seqs[1:] + seqs[:1]))


def _sa_available() -> bool:
    try:
        from heuristics.assigners import SAAssigner  # noqa: F401
    except ImportError:
        return False
    return True


def test_same_trace_two_schedulers_same_uplinks() -> None:
    """Common random numbers: under different schedulers (greedy MRTA, a replayed plan that
    moves the work to other AGVs, SA/LNS when available) the simulator asks the trace slot by
    slot and gets the same outcomes, whatever the AGVs do."""
    simulate = _simulate()
    inst = _instance(4)
    trace = generate_trace(parse_channel_spec(SPEC), 4, 3000, np.random.default_rng(5))
    schedulers: list[tuple[dict[str, Any], Any]] = [
        ({"mrta": "greedy"}, None),
        ({"mrta": "greedy"}, _rotated_greedy_plan(inst)),
    ]
    if _sa_available():
        schedulers.append(({"mrta": "sa", "params": {"time_limit": 0.2}}, None))
    runs = []
    for kw, plan in schedulers:
        rec = RecordingTrace(trace)
        cfg = _sim_config(scheme="comm", slot_cap=3000, **kw)
        res = simulate(inst, cfg, seed=1, plan=plan, trace=rec)
        assert not res.metrics["failed"]
        runs.append((rec, res.metrics))
    # The schedulers really behave differently (else the test would prove nothing).
    assert len({(m["makespan"], m["replans"], m["mean_info_age"]) for _, m in runs}) > 1
    for (a, _), (b, _) in itertools.pairwise(runs):
        common = sorted(set(a.seen) & set(b.seen))
        assert len(common) > 10
        # Every slot both episodes ran is asked for, from 0 on, and answered the same.
        assert common == list(range(len(common)))
        for t in common:
            assert np.array_equal(a.seen[t], b.seen[t])
            assert np.array_equal(a.seen[t], trace.ok[t])


def test_channel_spec_is_common_random_numbers() -> None:
    """With ``channel=SPEC`` the simulator builds the trace from the seed alone: a rerun is
    identical, the per-AGV uplink rates of two schedulers agree when their episodes are
    equally long, and every rate is near the closed form. (The slot-by-slot check is
    test_same_trace_two_schedulers_same_uplinks.)"""
    simulate = _simulate()
    inst = _instance(4)
    cfg = _sim_config(scheme="comm", mrta="greedy", channel=SPEC)
    runs = [simulate(inst, cfg, seed=2, plan=plan) for plan in (None, _rotated_greedy_plan(inst))]
    runs.append(simulate(inst, cfg, seed=2))  # the same scheduler again: identical
    for res in runs:
        assert not res.metrics["failed"]
    timing = {"runtime_s", "planner_cpu_s", "assign_cpu_s"}
    same = [{k: v for k, v in r.metrics.items() if k not in timing} for r in (runs[0], runs[2])]
    assert same[0] == same[1]
    (a, b) = (r.metrics for r in runs[:2])
    if a["makespan"] == b["makespan"]:
        assert runs[0].per_agent["uplink_success_rate"] == runs[1].per_agent["uplink_success_rate"]
    exact = p_success(parse_channel_spec(SPEC), 4)
    for m in (a, b):
        assert abs(m["uplink_success_rate"] - exact) < 0.15


def test_comm_reports_trace_uplink_rate() -> None:
    """comm with a contention trace runs, and its uplink_success_rate is the trace's mean
    over the slots it ran (within a few slots' worth of rounding of where the count stops)."""
    simulate = _simulate()
    inst = _instance(5)
    trace = generate_trace(parse_channel_spec("C=3,S=1,D=2"), 5, 4000, np.random.default_rng(0))
    cfg = _sim_config(scheme="comm", mrta="greedy", slot_cap=4000)
    m = simulate(inst, cfg, seed=0, trace=trace).metrics
    assert not m["failed"]
    slots = int(m["makespan"])
    assert slots > 20
    mean = trace.ok[:slots].mean()
    per_slot_sd = trace.ok[:slots].mean(axis=1).std() / np.sqrt(slots)
    assert abs(m["uplink_success_rate"] - mean) <= max(2 / slots, 3 * per_slot_sd)


def test_ideal_vs_dead_channel_rates() -> None:
    """uplink_success_rate is 1 with an all-True trace and 0 with an all-False trace."""
    simulate = _simulate()
    inst = _instance(3)
    for value in (True, False):
        trace = ArrayTrace(np.full((3000, 3), value))
        cfg = _sim_config(scheme="comm", mrta="greedy", slot_cap=3000)
        m = simulate(inst, cfg, seed=0, trace=trace).metrics
        assert m["uplink_success_rate"] == pytest.approx(1.0 if value else 0.0)
