"""``agvbench generate | validate | inspect | evaluate`` through ``bench.cli.main``."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from bench.cli import instances as cli_instances
from instances.generate import GeneratorConfig
from instances.greedy import solve_greedy
from instances.io import load_instance, save_plan
from tests.bench.conftest import SETS, Runner, assert_one_line_error


# ------------------------------------------------------------------ generate
def test_generate_matches_the_shipped_file(cli: Runner, tmp_path: Path) -> None:
    out = tmp_path / "g.json"
    r = cli(
        "generate",
        "--preset",
        "small",
        "--agents",
        "3",
        "--lines",
        "4",
        "--seed",
        "1",
        "--name",
        "small-s1-k3-m8",
        "-o",
        out,
    )
    assert r.code == 0, r.err
    assert out.read_bytes() == (SETS / "small" / "small-s1-k3-m8.json").read_bytes()


def test_manifest_commands_reproduce_their_files(cli: Runner, tmp_path: Path) -> None:
    man = json.loads((SETS / "paper" / "manifest.json").read_text())
    row = next(r for r in man["files"] if r["file"] == "paper-s3-k50.json")
    argv = row["command"].split()[1:]
    argv[argv.index("-o") + 1] = str(tmp_path / "x.json")
    assert cli(*argv).code == 0
    assert (tmp_path / "x.json").read_bytes() == (SETS / "paper" / row["file"]).read_bytes()


def test_generate_to_stdout_is_the_file(cli: Runner) -> None:
    r = cli("generate", "--preset", "small", "--seed", "4")
    assert r.code == 0
    assert json.loads(r.out)["format"] == "agvbench-instance"


def test_every_generator_field_is_a_flag() -> None:
    import inspect

    params = set(inspect.signature(cli_instances.generate_cmd).parameters)
    assert {f"cfg__{name}" for name in GeneratorConfig.model_fields} <= params  # generated


def test_range_and_float_flags_reach_the_config(cli: Runner, tmp_path: Path) -> None:
    out = tmp_path / "g.json"
    r = cli(
        "generate",
        "--preset",
        "small",
        "--t-p",
        "3:4",
        "--tau",
        "2",
        "--deadline-slack",
        "2.5",
        "--refill-time",
        "3",
        "--blocked",
        "2",
        "-o",
        out,
    )
    assert r.code == 0, r.err
    inst = load_instance(out)
    assert {t.t_p for t in inst.tasks} <= {3, 4} and {t.tau for t in inst.tasks} == {2}
    assert inst.refill_time == 3 and len(inst.blocked) == 2
    assert inst.meta["generator"]["deadline_slack"] == 2.5  # type: ignore[index]


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        (["--agents", "-3"], ["--agents", ">= 1"]),
        (["--width", "0", "--height", "0"], ["--width"]),
        (["--preset", "small", "--width", "4"], ["--width", "width >= 6"]),
        (["--height", "5"], ["--stations-per-type"]),
        (["--t-p", "5:x"], ["--t-p", "LO:HI"]),
        (["--t-p", "9:2"], ["--t-p"]),
        (["--t-p", "0:3"], ["--t-p", ">= 1"]),
        (["--capacity", "5"], ["--capacity"]),
        (["--blocked", "95"], ["--blocked", "connected"]),
        (["--tasks-per-line", "12"], ["--tasks-per-line"]),
        (["--deadline-slack", "0.5"], ["--deadline-slack"]),
        (["--preset", "huge"], ["--preset", "huge"]),
        (["--agents", "many"], ["--agents"]),
        (["--no-such-flag"], ["--no-such-flag"]),
    ],
)
def test_impossible_generator_flags(
    cli: Runner, tmp_path: Path, argv: list[str], needles: list[str]
) -> None:
    out = tmp_path / "g.json"
    r = cli("generate", *argv, "-o", out)
    assert_one_line_error(r, *needles)
    assert not out.exists()


# ------------------------------------------------------------------ validate
def test_validate_shipped_file(cli: Runner, small_file: Path) -> None:
    r = cli("validate", small_file)
    assert r.code == 0 and "valid instance" in r.out and r.err == ""


def _corrupt(src: Path, dst: Path, edit: str) -> Path:
    d = json.loads(src.read_text())
    t = d["batches"][0]["lines"][0]["tasks"][0]
    if edit == "negative":
        t["t_p"] = -2
    elif edit == "nan":
        d["agents"][0]["stock"] = float("nan")
    elif edit == "station":
        t["delivery"] = 17
    elif edit == "unknown":
        d["speed"] = 1
    elif edit == "missing":
        del d["stations"]
    elif edit == "version":
        d["version"] = 9
    elif edit == "layout":
        d["layout"][0] = d["layout"][0].replace("0", "1", 1)  # station 0 is at (1, 0)
    dst.write_text(json.dumps(d))
    return dst


@pytest.mark.parametrize(
    ("edit", "needles"),
    [
        ("negative", ["batches[0].lines[0].tasks[0].t_p"]),
        ("nan", ["NaN"]),
        ("station", ["tasks[0].delivery", "station 17 does not exist"]),
        ("unknown", ["speed", "unknown field"]),
        ("missing", ["stations", "missing field"]),
        ("version", ["version", "9"]),
        ("layout", ["stations[0].cell", "layout shows"]),
    ],
)
def test_validate_bad_files(
    cli: Runner, small_file: Path, tmp_path: Path, edit: str, needles: list[str]
) -> None:
    bad = _corrupt(small_file, tmp_path / "bad.json", edit)
    assert_one_line_error(cli("validate", bad), str(bad), *needles)


@pytest.mark.parametrize("content", ["", "not json {", "[1]", '"agvbench-instance"'])
def test_validate_not_an_instance(cli: Runner, tmp_path: Path, content: str) -> None:
    p = tmp_path / "x.json"
    p.write_text(content)
    assert_one_line_error(cli("validate", p), str(p))


def test_validate_missing_file(cli: Runner, tmp_path: Path) -> None:
    assert_one_line_error(cli("validate", tmp_path / "none.json"), "no such file")


def test_validate_plan(cli: Runner, small_file: Path, tmp_path: Path) -> None:
    inst = load_instance(small_file)
    res = solve_greedy(inst)
    assert res.plan is not None and res.schedule is not None
    timed, bare = tmp_path / "timed.json", tmp_path / "bare.json"
    save_plan(timed, res.plan, res.schedule)
    save_plan(bare, res.plan)
    for p, how in ((timed, "saved times"), (bare, "evaluated times")):
        r = cli("validate", small_file, "--plan", p)
        assert r.code == 0 and "valid plan" in r.out and how in r.out, r.out
    d = json.loads(timed.read_text())
    d["times"][0]["delivered"] -= 1  # arrives before it could
    timed.write_text(json.dumps(d))
    r = cli("validate", small_file, "--plan", timed)
    assert r.code == 1 and "violation" in r.out


def test_validate_plan_with_unknown_task(cli: Runner, small_file: Path, tmp_path: Path) -> None:
    p = tmp_path / "p.json"
    p.write_text(
        json.dumps({"format": "agvbench-plan", "version": 1, "sequences": [[0, 1, 2, 3, 9], []]})
    )
    assert_one_line_error(cli("validate", small_file, "--plan", p), "unknown task 9")


# ------------------------------------------------------------------ inspect
def test_inspect_json(cli: Runner, paper_file: Path) -> None:
    r = cli("inspect", paper_file, "--json")
    assert r.code == 0
    d = r.json()
    assert {k: d[k] for k in ("agents", "tasks", "lines", "batches", "width", "height")} == {
        "agents": 10,
        "tasks": 240,
        "lines": 60,
        "batches": 4,
        "width": 10,
        "height": 10,
    }
    assert (d["stations"], d["resupply"], d["omega"]) == (20, 2, 4)
    assert d["releases"] == [0, 60, 120, 180]


def test_inspect_table_shows_the_floor(cli: Runner, small_file: Path) -> None:
    r = cli("inspect", small_file)
    assert r.code == 0
    inst = load_instance(small_file)
    for row in cli_instances.floor_ascii(inst):
        assert row in r.out
    assert "omega" in r.out


# ------------------------------------------------------------------ evaluate
def test_evaluate_json_agrees_with_the_evaluator(
    cli: Runner, paper_file: Path, tmp_path: Path
) -> None:
    inst = load_instance(paper_file)
    res = solve_greedy(inst)
    assert res.plan is not None and res.schedule is not None
    save_plan(tmp_path / "p.json", res.plan)
    r = cli("evaluate", paper_file, tmp_path / "p.json", "--json")
    assert r.code == 0
    d = r.json()
    assert d["makespan"] == res.makespan and d["feasible"] is True
    assert d["violations"] == [] and d["deadlock"] == []
    assert len(d["tasks"]) == 240
    assert [t["delivered"] for t in d["tasks"]] == [t.delivered for t in res.schedule.times]


def test_evaluate_reports_a_deadlock(cli: Runner, small_file: Path, tmp_path: Path) -> None:
    inst = load_instance(small_file)
    line = inst.lines[0].tasks  # stage 2 before stage 1 of the same line, on one AGV
    others = [m for m in range(inst.n_tasks) if m not in line]
    p = tmp_path / "dead.json"
    p.write_text(
        json.dumps(
            {"format": "agvbench-plan", "version": 1, "sequences": [[line[1], line[0]], others]}
        )
    )
    r = cli("evaluate", small_file, p, "--json")
    d = r.json()
    assert r.code == 1 and d["feasible"] is False and d["deadlock"]
    assert d["makespan"] is None and d["total_tardiness"] is None  # no summed -1 sentinels


def test_evaluate_of_reversed_sequences_names_the_cycle(
    cli: Runner, small_file: Path, tmp_path: Path
) -> None:
    """The issue's reproduction: a greedy plan with both AGVs' sequences reversed, no times."""
    inst = load_instance(small_file)
    res = solve_greedy(inst)
    assert res.plan is not None
    p = tmp_path / "dead.json"
    seqs = [list(reversed(s)) for s in res.plan.sequences]
    p.write_text(json.dumps({"format": "agvbench-plan", "version": 1, "sequences": seqs}))
    r = cli("evaluate", small_file, p)
    assert r.code == 1
    assert re.search(r"makespan -?\d", r.out) is None and "tardiness -" not in r.out
    assert "INFEASIBLE: the plan deadlocks, no makespan" in r.out
    assert re.search(r"deadlock: AGV \d waits: task \d+ needs task \d+ delivered", r.out)


def test_cli_is_a_console_script_without_tracebacks(tmp_path: Path) -> None:
    exe = Path(sys.executable).parent / "agvbench"
    r = subprocess.run(
        [str(exe), "generate", "--agents", "-3", "-o", str(tmp_path / "x")],
        capture_output=True,
        text=True,
        timeout=900,  # a hang cap only
    )
    assert r.returncode == 2
    assert r.stderr.strip() == "error: --agents: must be >= 1, got -3"
