"""``agvbench solve`` and ``agvbench demo`` through ``bench.cli.main``."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from bench.cli.demo import solve_summary
from instances.evaluate import evaluate
from instances.io import load_instance, read_plan_file
from instances.validate import validate_schedule
from tests.bench.conftest import Runner, assert_one_line_error

KEYS = {"method", "status", "makespan", "bound", "gap", "runtime_s"}


def test_greedy_json_and_plan_file(cli: Runner, paper_file: Path, tmp_path: Path) -> None:
    out = tmp_path / "plan.json"
    r = cli("solve", paper_file, "--method", "greedy", "--json", "-o", out)
    assert r.code == 0, r.err
    d = r.json()
    assert set(d) >= KEYS
    assert (d["method"], d["status"], d["agents"], d["tasks"]) == ("greedy", "feasible", 10, 240)
    inst = load_instance(paper_file)
    saved = read_plan_file(out, inst)
    assert saved.method == "greedy" and saved.makespan == d["makespan"]
    assert saved.times is not None
    sched = evaluate(inst, saved.plan)
    assert sched.makespan == d["makespan"] and sched.times == saved.times
    assert validate_schedule(inst, sched) == []


def test_greedy_table(cli: Runner, small_file: Path) -> None:
    r = cli("solve", small_file)
    assert r.code == 0 and "makespan" in r.out and "feasible" in r.out


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        (["--method", "magic"], ["--method", "magic"]),
        (["--method", "greedy", "--param", "alpha=0.9"], ["--param alpha", "greedy"]),
        (["--method", "greedy", "--param", "time_limit=3"], ["--param time_limit"]),
        (["--method", "sa", "--param", "threads=2"], ["--param threads"]),
        (["--method", "greedy", "--param", "warm_start=x.json"], ["--param warm_start"]),
        (
            ["--method", "cpsat", "--param", "time_limit=0"],
            ["--param time_limit", "greater than 0"],
        ),
        (["--method", "cpsat", "--param", "threads=0"], ["--param threads"]),
        (["--method", "sa", "--seed", "-1"], ["--seed"]),
        (["--method", "cpsat", "--param", "time_limit=soon"], ["--param time_limit"]),
        (["--method", "sa", "--param", "alpha"], ["--param", "key=value"]),
    ],
)
def test_bad_solve_flags(
    cli: Runner, small_file: Path, argv: list[str], needles: list[str]
) -> None:
    assert_one_line_error(cli("solve", small_file, *argv), *needles)


def test_bad_instance_file(cli: Runner, tmp_path: Path) -> None:
    p = tmp_path / "i.json"
    p.write_text('{"format": "agvbench-instance", "version": 1}')
    assert_one_line_error(cli("solve", p), str(p), "name: missing field")


def test_warm_start_from_another_fleet_is_rejected(
    cli: Runner, small_file: Path, tmp_path: Path
) -> None:
    other = small_file.parent / "small-s0-k3-m4.json"
    plan = tmp_path / "p.json"
    assert cli("solve", other, "-o", plan).code == 0
    r = cli("solve", small_file, "--method", "cpsat", "--param", f"warm_start={plan}")
    assert_one_line_error(r, str(plan), "3 sequences for 2 AGVs")


def test_sa_json(cli: Runner, small_file: Path, tmp_path: Path) -> None:
    out = tmp_path / "sa.json"
    r = cli(
        "solve",
        small_file,
        "--method",
        "sa",
        "--param",
        "iterations=100",
        "--seed",
        "3",
        "--json",
        "-o",
        out,
    )
    assert r.code == 0, r.err
    d = r.json()
    assert set(d) >= KEYS and d["method"] == "sa" and d["iterations"] <= 100
    again = cli(
        "solve", small_file, "--method", "sa", "--param", "iterations=100", "--seed", "3", "--json"
    ).json()
    assert again["makespan"] == d["makespan"]  # one seed, one answer
    inst = load_instance(small_file)
    sched = read_plan_file(out, inst).schedule()
    assert sched is not None and validate_schedule(inst, sched) == []


def test_sa_bad_parameter_names_the_flag(cli: Runner, small_file: Path) -> None:
    assert_one_line_error(
        cli("solve", small_file, "--method", "sa", "--param", "alpha=1.5"), "--param alpha"
    )


@pytest.mark.parametrize(
    "method",
    [
        "cpsat",
        "milp",
    ],
)
def test_exact_methods_prove_the_small_optimum(
    cli: Runner, small_file: Path, tmp_path: Path, method: str
) -> None:
    out = tmp_path / f"{method}.json"
    greedy = cli("solve", small_file, "--json").json()
    r = cli("solve", small_file, "--method", method, "--json", "-o", out)  # the budget decides
    assert r.code == 0, r.err
    d = r.json()
    assert d["status"] == "optimal" and d["makespan"] <= greedy["makespan"]
    assert d["bound"] is not None and d["bound"] <= d["makespan"]
    inst = load_instance(small_file)
    sched = read_plan_file(out, inst).schedule()
    assert sched is not None and validate_schedule(inst, sched) == []
    warm = cli("solve", small_file, "--method", method, "--param", f"warm_start={out}", "--json")
    assert warm.code == 0 and warm.json()["makespan"] == d["makespan"]


def test_unavailable_method_is_one_line(
    cli: Runner, small_file: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import sys

    monkeypatch.setitem(sys.modules, "heuristics.sa", None)  # import now raises ImportError
    assert_one_line_error(cli("solve", small_file, "--method", "sa"), "method sa is not available")


def test_demo_rows() -> None:
    rows = solve_summary(agents=5, seed=1, time_limit=1.0, quiet=True)
    assert rows[0]["method"] == "greedy" and rows[0]["validator"] == "ok"
    assert all(r["makespan"] is not None and r["makespan"] > 0 for r in rows)
    assert [r["method"] for r in rows] == ["greedy", "sa"]
    assert rows[1]["makespan"] <= rows[0]["makespan"]  # SA starts from greedy
    assert rows[1]["validator"] == "ok"


def test_demo_command(cli: Runner) -> None:
    r = cli("demo", "--agents", "3", "--time-limit", "0.5", "--json")
    assert r.code == 0, r.err
    assert json.loads(r.out)[0]["method"] == "greedy"
    assert_one_line_error(cli("demo", "--agents", "0"), "--agents")
