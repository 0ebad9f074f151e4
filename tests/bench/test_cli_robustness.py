"""The reproductions of issue 13, each through ``agvbench``: exit code, one line naming the
argument, and for the writers, nothing written."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.bench.conftest import Runner, assert_one_line_error


# ------------------------------------------------------------------ sizes
def test_generate_refuses_infinite_slack(cli: Runner, tmp_path: Path) -> None:
    out = tmp_path / "x.json"
    for value in ("inf", "nan"):
        r = cli("generate", "--deadline-slack", value, "-o", out)
        assert_one_line_error(r, "--deadline-slack", "finite")
    assert not out.exists()


def test_generate_refuses_more_tasks_than_the_limit(cli: Runner, tmp_path: Path) -> None:
    out = tmp_path / "big.json"
    r = cli("generate", "--preset", "paper", "--lines", "100000", "-o", out)
    assert_one_line_error(r, "--lines", "100000 lines x 4 tasks", "20,000 tasks")
    assert not out.exists()


def test_an_instance_file_past_the_task_limit_is_refused_before_parsing(
    cli: Runner, tmp_path: Path
) -> None:
    tasks = [{}] * 60_000  # counted, never validated
    lines = [{"id": i, "tasks": tasks} for i in range(2)]
    doc = {"format": "agvbench-instance", "version": 1, "batches": [{"lines": lines}]}
    p = tmp_path / "huge.json"
    p.write_text(json.dumps(doc))
    for cmd in ("validate", "inspect", "simulate", "solve"):
        assert_one_line_error(cli(cmd, p), "120000 tasks exceed the limit of 20,000")


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        (("analytic", "-K", "1:10000000"), ("--agents", "more than 10,000 values")),
        (("analytic", "-K", "1:5000", "-S", "1:30"), ("points exceed the limit of 100,000",)),
        (("montecarlo", "-K", "10000"), ("--slots", "100000 slots x 10000 AGVs", "limit")),
    ],
)
def test_channel_grids_past_the_limit_are_refused(
    cli: Runner, argv: tuple[str, ...], needles: tuple[str, ...]
) -> None:
    assert_one_line_error(cli("channel", *argv), *needles)


def test_channel_trace_past_the_cell_limit_writes_nothing(cli: Runner, tmp_path: Path) -> None:
    out = tmp_path / "t.npz"
    r = cli("channel", "trace", "-K", "100000", "--slots", "100000", "-o", out)
    assert_one_line_error(r, "--slots", "exceeds the limit of 100,000,000 slot-AGV cells")
    assert not out.exists()


def test_a_trace_declaring_a_huge_slot_count_is_refused(
    cli: Runner, small_file: Path, tmp_path: Path
) -> None:
    tr = tmp_path / "big.csv"
    tr.write_text("# n_slots=999999999999\nslot,agv,uplink_ok\n0,0,1\n")
    r = cli("simulate", small_file, "--channel", f"model=file,path={tr}", "--mrta", "greedy")
    assert_one_line_error(r, "big.csv", "999999999999 slots", "exceeds the limit")
    assert_one_line_error(cli("channel", "inspect", tr), "exceeds the limit")


# ------------------------------------------------------------------ writers
def _tree(root: Path) -> dict[str, bytes | None]:
    """Every path under ``root`` with its bytes (None for folders): what a command wrote."""
    return {
        str(p.relative_to(root)): (p.read_bytes() if p.is_file() else None)
        for p in sorted(root.rglob("*"))
    }


@pytest.fixture
def no_episode(monkeypatch: pytest.MonkeyPatch) -> None:
    """A writer check must come before the episode: running one fails the test."""
    import bench.compose

    def ran(*args: object, **kwargs: object) -> None:
        raise AssertionError("the episode ran before the output path was checked")

    monkeypatch.setattr(bench.compose, "simulate", ran)


@pytest.mark.parametrize(
    ("where", "needles"),
    [
        ("out.txt", ("--animate", "out.txt must end in .gif")),
        ("adir", ("--animate", "is a directory")),
        ("nope/x.gif", ("--animate", "nope does not exist")),
    ],
)
def test_simulate_animate_is_checked_before_the_episode(
    cli: Runner, small_file: Path, tmp_path: Path, no_episode: None, where: str, needles: tuple
) -> None:
    (tmp_path / "adir").mkdir()
    before = _tree(tmp_path)
    r = cli("simulate", small_file, "--mrta", "greedy", "--animate", tmp_path / where)
    assert_one_line_error(r, *needles)
    assert _tree(tmp_path) == before


def test_simulate_events_to_a_directory_or_missing_parent(
    cli: Runner, small_file: Path, tmp_path: Path, no_episode: None
) -> None:
    for where in (tmp_path, tmp_path / "nope" / "e.jsonl"):
        r = cli("simulate", small_file, "--mrta", "greedy", "--events", where)
        assert_one_line_error(r, "--events")
    assert not (tmp_path / "nope").exists()


@pytest.mark.parametrize("target", ["p.txt", "somedir", "nope/p.png"])
def test_channel_plot_is_checked_first(cli: Runner, tmp_path: Path, target: str) -> None:
    (tmp_path / "somedir").mkdir()
    before = _tree(tmp_path)
    r = cli("channel", "analytic", "-K", "1:3", "--plot", tmp_path / target)
    assert_one_line_error(r, "--plot")
    assert _tree(tmp_path) == before  # in particular no somedir.png
    assert_one_line_error(cli("channel", "repro", "--plot", tmp_path / target), "--plot")


@pytest.mark.parametrize(
    "argv",
    [
        ("channel", "analytic", "--csv", "{d}/rows.txt"),
        ("channel", "trace", "-o", "{d}/t.txt"),
        ("channel", "trace", "-o", "{d}"),
        ("generate", "-o", "{d}"),
        ("generate", "-o", "{d}/nope/x.json"),
        ("solve", "{small}", "-o", "{d}"),
        ("table", "exact", "-o", "{d}/nope/t.md"),
        ("table", "sa", "-o", "{d}"),
        ("table", "schemes", "-o", "{d}/nope/t.md"),
        ("table", "sim-gap", "-o", "{d}"),
        ("table", "reference-gaps", "-o", "{d}"),
        ("table", "bound-probes", "-o", "{d}"),
    ],
)
def test_every_writer_refuses_a_bad_path_before_working(
    cli: Runner, small_file: Path, tmp_path: Path, argv: tuple[str, ...]
) -> None:
    before = _tree(tmp_path)
    r = cli(*(a.format(d=tmp_path, small=small_file) for a in argv))
    assert_one_line_error(r, argv[-2])
    assert _tree(tmp_path) == before


# ------------------------------------------------------------------ store and report
@pytest.fixture
def store(cli: Runner, tmp_path: Path) -> Path:
    db = tmp_path / "s.sqlite"
    r = cli("sweep", "smoke", "--quick", "--workers", "1", "--db", db, "--no-report")
    assert r.code == 0, r.err
    return db


def test_sweep_db_that_is_a_directory(cli: Runner, tmp_path: Path) -> None:
    r = cli("sweep", "smoke", "--quick", "--workers", "1", "--db", tmp_path, "--no-report")
    assert_one_line_error(r, "--db", "is a directory")
    assert list(tmp_path.iterdir()) == []


def test_sweep_with_an_unknown_mrta_runs_nothing(cli: Runner, tmp_path: Path) -> None:
    r = cli("sweep", "smoke", "--quick", "--mrta", "bogus", "--db", tmp_path / "s.sqlite")
    assert_one_line_error(r, "--mrta", "bogus")
    assert list(tmp_path.iterdir()) == []


def test_report_out_that_is_a_file(cli: Runner, store: Path, tmp_path: Path) -> None:
    out = tmp_path / "report.txt"
    out.write_text("keep me\n")
    assert_one_line_error(cli("report", "--db", store, "--out", out), "--out", "not a directory")
    assert out.read_text() == "keep me\n"


def test_report_never_writes_to_the_store(cli: Runner, store: Path, tmp_path: Path) -> None:
    before = store.read_bytes()
    r = cli("report", "--db", store, "--out", tmp_path / "rep")
    assert r.code == 0, r.err
    assert store.read_bytes() == before


def test_report_skips_and_counts_corrupted_rows(cli: Runner, store: Path, tmp_path: Path) -> None:
    import sqlite3

    conn = sqlite3.connect(store)
    with conn:
        conn.execute(
            "UPDATE runs SET metrics='{not json' WHERE rowid = (SELECT MIN(rowid) FROM runs)"
        )
    conn.close()
    r = cli("report", "--db", store, "--out", tmp_path / "rep", "--json")
    assert r.code == 0, r.err
    assert "smoke: 1 corrupted stored rows skipped" in r.err and "Traceback" not in r.err
    assert r.json()["skipped"] == {"smoke": 1}
    md = (tmp_path / "rep" / "smoke.md").read_text()
    assert "5 runs done" in md and "1 corrupted stored rows skipped" in md


@pytest.mark.parametrize("kind", ["empty", "foreign", "text"])
def test_report_on_a_file_that_is_not_a_store(cli: Runner, tmp_path: Path, kind: str) -> None:
    import sqlite3

    db = tmp_path / "x.sqlite"
    if kind == "empty":
        db.write_bytes(b"")
    elif kind == "text":
        db.write_text("hello\n")
    else:
        conn = sqlite3.connect(db)
        conn.execute("CREATE TABLE notes (t TEXT)")
        conn.commit()
        conn.close()
    before = db.read_bytes()
    r = cli("report", "--db", db, "--out", tmp_path / "rep")
    assert_one_line_error(r, "--db", "not an agvbench results file")
    assert db.read_bytes() == before and not (tmp_path / "rep").exists()


# ------------------------------------------------------------------ channel specs (issue 12's caps)
@pytest.mark.parametrize("spec", ["C=99999999999999999999", "C=1000000,S=2"])
def test_simulate_refuses_channel_sizes_past_the_caps(
    cli: Runner, small_file: Path, spec: str, no_episode: None
) -> None:
    r = cli("simulate", small_file, "--mrta", "greedy", "--channel", spec)
    assert_one_line_error(r, "channels must be <= 10000")


def test_simulate_accepts_the_downlink_spelling_it_prints(cli: Runner, small_file: Path) -> None:
    r = cli("simulate", small_file, "--mrta", "greedy", "--channel", "C=60,downlink=uplink-ok")
    assert r.code == 0, r.err


# ------------------------------------------------------------------ crashes
def test_a_crashing_plugin_gets_one_line_naming_its_file(
    cli: Runner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, small_file: Path
) -> None:
    (tmp_path / "crashing_mod.py").write_text(
        "def solve(inst, params, rng):\n    raise ValueError('a bug in the plugin')\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    r = cli("solve", small_file, "--method", "crashing_mod:solve")
    assert_one_line_error(
        r,
        "plugin 'crashing_mod:solve'",
        "raised ValueError: a bug in the plugin",
        "crashing_mod.py",
    )


def test_an_internal_error_is_one_line_with_its_own_exit_code(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from bench.cli.common import INTERNAL_ERROR, run_guarded
    from instances.evaluate import evaluate

    assert run_guarded(lambda: evaluate(None, None)) == INTERNAL_ERROR  # type: ignore[arg-type]
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "internal error, please report it: AttributeError" in err
    assert "instances/evaluate.py" in err
    monkeypatch.setenv("AGVBENCH_TRACEBACK", "1")
    with pytest.raises(AttributeError):
        run_guarded(lambda: evaluate(None, None))  # type: ignore[arg-type]


def test_table_outputs_and_name_lists_are_checked_before_any_work(
    cli: Runner, tmp_path: Path
) -> None:
    missing = tmp_path / "no" / "x.csv"
    assert_one_line_error(cli("table", "sa-floor", "--csv", missing), "--csv", "does not exist")
    assert_one_line_error(cli("table", "sa-floor", "-o", tmp_path), "--output")
    for cmd, flag in (("sa-sets", "--sets"), ("reference-gaps", "--methods")):
        assert_one_line_error(cli("table", cmd, flag, " , "), flag, "expected NAME")


def test_simulate_takes_the_fallback_in_the_spec_or_as_flags(cli: Runner, small_file: Path) -> None:
    """``fallback=local`` in the channel spec and ``--fallback local`` give the same episode
    (with its safety stays reported); a bad value or a contradiction is one line, exit 2."""
    base = ("simulate", small_file, "--mrta", "greedy", "--json")
    spec = cli(*base, "--channel", "model=silent,fallback=local,stale_after=2")
    flags = cli(*base, "--channel", "model=silent", "--fallback", "local", "--stale-after", "2")
    assert spec.code == flags.code == 0, spec.err + flags.err
    drop = ("runtime_s", "planner_cpu_s", "assign_cpu_s")
    a, b = ({k: v for k, v in r.json().items() if k not in drop} for r in (spec, flags))
    assert a == b and "safety_slots" in a
    bad = cli(*base, "--channel", "C=1,fallback=remote")
    assert_one_line_error(bad, "fallback")
    both = cli(*base, "--channel", "C=1,fallback=local", "--fallback", "none")
    assert_one_line_error(both, "--fallback", "the channel spec says local")
    local = cli(*base, "--scheme", "local", "--fallback", "local")
    assert_one_line_error(local, "--fallback", "applies to --scheme comm")
