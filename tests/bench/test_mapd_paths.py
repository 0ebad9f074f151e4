"""``agvbench mapd --paths`` writes the documented format and ``--check`` verifies it without
the planner: the benchmark's run passes, injected swaps, vertex conflicts, jumps, blocked
cells and unserved or early tasks fail."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from bench.mapd_paths import check
from instances.maps import parse_map
from tests.bench.conftest import Runner, assert_one_line_error

WAREHOUSE = ("mapd", "warehouse.map", "--pd", "warehouse.map.pd")


@pytest.fixture(scope="module")
def benchmark_paths(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from bench.cli import main

    out = tmp_path_factory.mktemp("mapd") / "p.json"
    args = [*WAREHOUSE, "--agents", "50", "--tasks", "500", "--seed", "0", "--paths", str(out)]
    assert main(args) == 0
    return out


def test_paths_file_has_the_documented_format(benchmark_paths: Path) -> None:
    doc = json.loads(benchmark_paths.read_text())
    assert list(doc) == ["map", "agents", "tasks"] and doc["map"] == "warehouse.map"
    assert len(doc["agents"]) == 50 and len({len(p) for p in doc["agents"]}) == 1
    horizon = len(doc["agents"][0])
    assert all(len(c) == 2 and 0 <= c[0] < 35 and 0 <= c[1] < 21 for p in doc["agents"] for c in p)
    assert len(doc["tasks"]) == 500 and [t["id"] for t in doc["tasks"]] == list(range(500))
    keys = ["id", "pickup", "delivery", "release", "agent", "picked", "delivered"]
    assert all(list(t) == keys for t in doc["tasks"])
    assert max(t["delivered"] for t in doc["tasks"]) == horizon - 1  # the last step ends it
    warehouse = (Path(__file__).parents[2] / "instances/maps/warehouse.map").read_text()
    rows = warehouse.splitlines()[-21:]
    t0 = doc["tasks"][0]  # x is the column and y the row of the .map file
    assert rows[t0["pickup"][1]][t0["pickup"][0]] in ".GS"


def test_check_passes_the_written_file(cli: Runner, benchmark_paths: Path) -> None:
    r = cli("mapd", "--check", benchmark_paths)
    assert r.code == 0, r.out
    assert "valid: 50 agents" in r.out and "all 500 tasks served" in r.out


def test_check_fails_on_an_injected_swap(
    cli: Runner, benchmark_paths: Path, tmp_path: Path
) -> None:
    doc = json.loads(benchmark_paths.read_text())
    paths = doc["agents"]
    t = next(t for t in range(len(paths[0]) - 1) if paths[0][t] != paths[0][t + 1])
    u, v = paths[0][t], paths[0][t + 1]
    paths[1][t], paths[1][t + 1] = v, u  # agent 1 crosses agent 0 on the same edge
    bad = tmp_path / "swap.json"
    bad.write_text(json.dumps(doc))
    r = cli("mapd", "--check", bad)
    assert r.code == 1 and "INVALID" in r.out
    assert f"t={t}->{t + 1}: agents 0 and 1 swap {u} <-> {v}" in r.out


CORRIDOR = parse_map("type octile\nheight 2\nwidth 4\nmap\n....\n.@..\n", "corridor")


def _doc(agents: list[list[list[int]]], tasks: list[dict[str, object]] | None = None) -> dict:
    return {"map": "corridor.map", "agents": agents, "tasks": tasks or []}


def _task(**kw: object) -> dict[str, object]:
    base = {"id": 0, "pickup": [0, 0], "delivery": [3, 0], "release": 0, "agent": 0,
            "picked": 0, "delivered": 3}  # fmt: skip
    return {**base, **kw}


def test_check_accepts_legal_paths_and_a_served_task() -> None:
    walk = [[0, 0], [1, 0], [2, 0], [3, 0]]
    other = [[3, 1], [3, 1], [2, 1], [2, 1]]  # the right-hand agent steps aside
    assert check(_doc([walk, other], [_task()]), CORRIDOR) == []


@pytest.mark.parametrize(
    ("agents", "tasks", "needle"),
    [
        ([[[0, 0], [1, 0]], [[1, 0], [0, 0]]], [], "agents 0 and 1 swap [0, 0] <-> [1, 0]"),
        ([[[0, 0], [1, 0]], [[2, 0], [1, 0]]], [], "t=1: vertex conflict of agents 0 and 1"),
        ([[[0, 0], [2, 0]]], [], "agent 0 t=1: jumps from [0, 0] to [2, 0]"),
        ([[[0, 0], [1, 0], [1, 1]]], [], "agent 0 t=2: cell [1, 1] is blocked"),
        ([[[0, 0], [1, 0]], [[3, 0]]], [], "agent 1: 1 timesteps, agent 0 has 2"),
        ([[[0, 0], [1, 0], [2, 0], [3, 0]]], [_task(delivered=-1)], "task 0: not served"),
        ([[[0, 0], [1, 0], [2, 0], [3, 0]]], [_task(release=1)], "needs release 1 <= picked 0"),
        ([[[1, 0], [1, 0], [2, 0], [3, 0]]], [_task()], "at [1, 0] at t=0, not its pickup"),
        ([[[0, 0], [1, 0], [2, 0], [2, 0]]], [_task()], "at t=3, not its delivery"),
        (
            [[[0, 0], [1, 0], [2, 0], [3, 0]]],
            [_task(), _task(id=1, pickup=[1, 0], picked=1, delivered=2, delivery=[2, 0])],
            "agent 0: carries tasks 0 and 1 at once",
        ),
    ],
)
def test_check_names_each_fault(agents: list, tasks: list, needle: str) -> None:
    problems = check(_doc(agents, tasks), CORRIDOR)
    assert any(needle in p for p in problems), problems


def test_bad_paths_files_and_flags_are_one_line_errors(
    cli: Runner, tmp_path: Path, benchmark_paths: Path
) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text("{")
    assert_one_line_error(cli("mapd", "--check", bad), "--check", "not JSON")
    bad.write_text(json.dumps({"map": "warehouse.map", "agents": [[[0, 0]]], "tasks": [{}]}))
    assert_one_line_error(cli("mapd", "--check", bad), "tasks", "task 0")
    assert_one_line_error(cli(*WAREHOUSE, "--check", benchmark_paths), "--check", "no MAP")
    assert_one_line_error(cli(*WAREHOUSE, "--runs", "2", "--paths", tmp_path / "p.json"),
                          "--paths", "one run")  # fmt: skip
    assert_one_line_error(cli(*WAREHOUSE, "--paths", tmp_path / "p.txt"), "--paths", ".json")
    assert_one_line_error(cli("mapd"), "MAP")


def test_the_checker_imports_no_planner_or_simulator() -> None:
    import subprocess
    import sys

    code = "import sys, bench.mapd_paths; print(sorted(m for m in sys.modules if m.startswith(('sim', 'heuristics'))))"  # noqa: E501
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=900)
    assert r.returncode == 0 and r.stdout.strip() == "[]", r.stdout + r.stderr
