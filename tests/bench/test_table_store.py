"""``agvbench table``: one experiment path. Each table's runs go through the runner into a
store; the renderers read the stored rows only (they import no solver and no simulator), and
a rerun on the same ``--db`` reuses the finished runs."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from bench.experiments import runs
from bench.experiments.files import file_spec
from bench.experiments.kinds import KIND_NAMES
from bench.experiments.table_sweeps import SETS, exact_params
from bench.report.bound_probes import probe_row
from bench.report.sa_floor import episode_rows
from bench.report.schemes import compare, gap_rows
from bench.report.stored import StoredRun
from tests.bench.conftest import Runner, md_rows

RENDERERS = (
    "bench.report",
    "bench.report.exact",
    "bench.report.sa",
    "bench.report.sa_floor",
    "bench.report.sa_sets",
    "bench.report.schemes",
    "bench.report.bound_probes",
    "bench.report.gaps",
)
# what computes results: the solvers, the simulator's episodes, the run kinds and the runner
FORBIDDEN = ("models", "heuristics", "ortools", "pyomo", "numba")
FORBIDDEN_MODULES = (
    "bench.compose",
    "bench.hybrid",
    "bench.experiments.runs",
    "bench.experiments.runner",
    "bench.experiments.backends",
    "sim.episode",
)


def test_the_report_and_the_table_renderers_import_no_solver_and_no_simulator() -> None:
    code = (
        "import sys\n"
        + "".join(f"import {m}\n" for m in RENDERERS)
        + f"bad = [m for m in sys.modules if m.split('.')[0] in {FORBIDDEN!r} "
        f"or m in {FORBIDDEN_MODULES!r}]\n"
        "print(sorted(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


def test_every_run_kind_is_named_in_the_light_list() -> None:
    assert tuple(runs.RUN_KINDS) == KIND_NAMES


def _no_computing(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every run kind raises: a table made now can only read the store."""

    def refuse(config: dict[str, Any], seed: int) -> dict[str, Any]:
        raise AssertionError("a run was executed")

    for kind in runs.RUN_KINDS:
        monkeypatch.setitem(runs.RUN_KINDS, kind, refuse)


def test_table_exact_runs_through_the_store_and_a_rerun_only_reads_it(
    cli: Runner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The first call solves (greedy, CP-SAT, MILP per file) into ``--db``; the second, with
    every run kind refusing, prints the same table (timings too: they are the stored ones)."""
    folder = tmp_path / "two"
    folder.mkdir()
    for name in ("small-s0-k2-m4", "small-s0-k3-m8"):
        (folder / f"{name}.json").write_bytes((SETS / "small" / f"{name}.json").read_bytes())
    db = tmp_path / "t.sqlite"
    args = ("table", "exact", "--set-dir", folder, "--cpsat-limit", "5", "--milp-limit", "5")
    first = cli(*args, "--db", db)
    assert first.code == 0, first.err
    head, *body = md_rows(first.out)
    assert head[:4] == ["instance", "K", "tasks", "greedy"] and len(body) == 2
    assert [r[0] for r in body] == ["small-s0-k2-m4", "small-s0-k3-m8"]
    assert all(r[4] == r[8] == "optimal" and r[5] == r[9] and r[-1] == "yes" for r in body)
    _no_computing(monkeypatch)
    again = cli(*args, "--db", db)
    assert again.code == 0, again.err
    assert again.out == first.out


def test_a_failed_run_ends_the_table_with_one_error_line(
    cli: Runner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _no_computing(monkeypatch)
    r = cli("table", "sim-gap", "--seeds", "0", "--db", tmp_path / "t.sqlite")
    assert r.code == 1 and r.out == ""
    err = [ln for ln in r.err.splitlines() if ln.startswith("error:")]
    assert len(err) == 1 and "runs failed" in err[0] and "a run was executed" in err[0]


def test_exact_params_are_the_budgeted_model_alone() -> None:
    """What the tables gave models.params.budgeted, through the registry without SA/LNS."""
    from bench.registry import method
    from models.params import budgeted

    made = method("cpsat", "method").make_params(exact_params(5.0, threads=2))
    assert made.sa_start is False
    assert made.exact() == budgeted(5.0, threads=2)


def _run(point: dict[str, Any], seed: int, **metrics: Any) -> StoredRun:
    return StoredRun(point, seed, metrics)


def test_sa_floor_pairs_the_two_episodes_of_each_seed() -> None:
    stored = [
        _run({"case": 0, "K": 5, "mrta": m}, s, makespan=100 + s + (m == "sa"), runtime_s=1.0)
        for s in (1, 0)
        for m in ("sa", "greedy")
    ]
    rows = episode_rows(sorted(stored, key=lambda r: r.seed))
    assert [(r["agents"], r["seed"]) for r in rows] == [(5, 0), (5, 1)]
    assert [r["sa_makespan"] - r["greedy_makespan"] for r in rows] == [1, 1]
    assert list(rows[0]) == ["agents", "seed", "greedy_makespan", "greedy_s", "sa_makespan", "sa_s"]


def test_schemes_rows_follow_the_variants_order_and_sim_gap_joins_its_runs() -> None:
    eps = [
        _run({"case": 0, "K": 4, "variant": v}, 0, makespan=m, failed=False, n_agents=4)
        for v, m in (("comm", 10), ("local", 20))
    ]
    rows = compare(eps, ["local", "comm"])
    assert [(r["variant"], r["makespan"]) for r in rows] == [("local", 20), ("comm", 10)]
    assert "n_agents" not in rows[0] and rows[0]["agents"] == 4
    replay = {f"{s}_makespan": 30 + i for i, s in enumerate(("uncontrolled", "local", "comm"))}
    case = [
        _run({"case": 0, "run": "replay"}, 3, status="optimal", makespan=28, **replay),
        _run({"case": 0, "run": "greedy"}, 3, makespan=29),
        *(
            _run({"case": 0, "run": "online", "scheme": s}, 3, makespan=40 + i)
            for i, s in enumerate(("uncontrolled", "local", "comm"))
        ),
    ]
    (row,) = gap_rows(case)
    assert row == {
        "seed": 3,
        "status": "optimal",
        "optimum": 28,
        "greedy_est": 29,
        "uncontrolled_online": 40,
        "uncontrolled_replay": 30,
        "local_online": 41,
        "local_replay": 31,
        "comm_online": 42,
        "comm_replay": 32,
    }


def test_bound_probe_row_of_a_travel_bound_entry() -> None:
    """A K = 2 medium entry through the bound_probe run kind: the stored plan travels at
    least the route LP, and its makespan is at least its travel / K; the metrics are JSON."""
    f = SETS / "medium" / "medium-s1-k2-m16.json"
    plan = SETS / "medium" / "medium-s1-k2-m16.best.plan.json"
    config = {"instance": file_spec(f), "plan": file_spec(plan), "relax_s": 1.0, "step": 5}
    metrics = runs.run("bound_probe", config, 0)
    assert json.loads(json.dumps(metrics)) == metrics
    row = probe_row(metrics)
    name, k, best, bound, travel_k, lp_k, over = row[:7]
    assert (name, k) == ("medium-s1-k2-m16", 2)
    assert float(lp_k) <= float(travel_k) <= best and bound <= best
    assert not over.startswith("-")
    assert row[8] == "route LP binds" or row[8] == "-" or row[8][0] in "+-"


def test_the_tables_episodes_are_the_episodes_they_simulated_before() -> None:
    """The planned episode settings are the SimConfig the tables built themselves before
    issue 26 (so the same episodes): sa-floor's comm pair and each scheme variant."""
    from bench.experiments.canonical import sim_config
    from bench.experiments.plan import expand
    from bench.experiments.table_sweeps import SCHEME_VARIANTS, sa_floor_sweep, schemes_sweep
    from sim.config import SimConfig

    for spec in expand(sa_floor_sweep([5, 7], [0, 3])):
        assert spec.config["instance"] == {"preset": "paper", "agents": spec.point["K"]}
        assert sim_config(spec.config["sim"]) == SimConfig(scheme="comm", mrta=spec.point["mrta"])
    planned = expand(schemes_sweep([4], [1], list(SCHEME_VARIANTS), "sa"))
    assert len(planned) == len(SCHEME_VARIANTS)
    for spec in planned:
        want = SimConfig(mrta="sa", **SCHEME_VARIANTS[spec.point["variant"]])
        assert sim_config(spec.config["sim"]) == want and spec.seed == 1


def test_sa_tables_gap_to_the_optimum_from_stored_rows() -> None:
    from bench.report.sa import SPACES, sa_tables

    point = {"part": "small", "case": 0, "instance": "x", "K": 2}
    stored = [
        _run({**point, "run": "optimum"}, 0, status="optimal", makespan=40),
        _run({**point, "run": "greedy"}, 0, makespan=50),
        *(
            _run({**point, "run": space}, s, makespan=40 + s + 2 * i, time_s=0.5 + s)
            for i, space in enumerate(SPACES)
            for s in (0, 1, 2)
        ),
    ]
    text = sa_tables(stored)
    (row,) = md_rows(text)[1:]
    # medians 41, 43, 45 over the optimum 40: 2.5%, 7.5%, 12.5%; slowest 2.50 s each
    small = ["x", "2", "40", "50"]
    assert row == [*small, "41", "2.5%", "2.50", "43", "7.5%", "2.50", "45", "12.5%", "2.50"]
    assert "- **fcfs**: median gap 7.5%, largest 7.5% over 1 proven instances" in text
