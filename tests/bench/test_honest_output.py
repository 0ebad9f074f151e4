"""What the CLI says matches what it did: a failed episode exits 1, ``solve -o`` writes only
the plan its exit code promises, no ``±`` without a spread, every written file is named,
progress without a terminal, tables at their full width in a pipe, Ctrl-C says how to resume."""

from __future__ import annotations

import io
import re
import time
from pathlib import Path

import pytest

from tests.bench.conftest import Runner, tight_instance

WAREHOUSE = ("mapd", "warehouse.map", "--pd", "warehouse.map.pd")


def test_failed_episode_exits_1_with_one_line(cli: Runner, small_file: Path) -> None:
    args = ("simulate", small_file, "--mrta", "greedy", "--slot-cap", "5", "--json")
    r = cli(*args)
    assert r.code == 1
    assert r.json()["failed"] is True  # the metrics are still printed
    assert r.err.splitlines() == [
        "error: episode failed: slot cap 5 reached with 0 of 4 tasks delivered"
    ]
    kept = cli(*args, "--allow-failed")
    assert kept.code == 0 and kept.json()["failed"] is True
    assert kept.err.startswith("note: episode failed")
    ok = cli("simulate", small_file, "--mrta", "greedy", "--json")
    assert ok.code == 0 and ok.json()["failed"] is False and ok.err == ""


def test_solve_writes_no_plan_on_exit_1(cli: Runner, tmp_path: Path, small_file: Path) -> None:
    out = tmp_path / "plan.json"
    r = cli("solve", tight_instance(cli, tmp_path), "--method", "greedy", "-o", out)
    assert r.code == 1 and "infeasible" in r.out
    assert not out.exists()
    assert f"note: {out} not written: status infeasible" in r.err
    good = cli("solve", small_file, "--method", "greedy", "-o", out, "--json")
    assert good.code == 0 and out.is_file()
    assert good.json()["status"] == "feasible"
    assert f"wrote {out}" in good.err
    assert "on exit 1 nothing is written" in " ".join(
        re.sub(r"[│ ]+", " ", cli("solve", "--help").out).split()
    )


def test_mapd_shows_no_spread_for_one_run(cli: Runner) -> None:
    args = (*WAREHOUSE, "--agents", "8", "--tasks", "20", "--method", "greedy", "--method", "tp")
    one = cli(*args)
    assert one.code == 0, one.err
    assert "±" not in one.out and "one run per method" in one.out
    assert re.search(r"greedy\s+│\s+1\s+│\s+\d+\.\d\d\s+│", one.out)
    two = cli(*args, "--runs", "2")
    assert two.code == 0 and "±" in two.out


def test_simulate_names_the_files_it_writes(cli: Runner, small_file: Path, tmp_path: Path) -> None:
    events, gif = tmp_path / "ev.jsonl", tmp_path / "floor.gif"
    r = cli("simulate", small_file, "--mrta", "greedy", "--events", events, "--animate", gif,
            "--json")  # fmt: skip
    assert r.code == 0, r.err
    assert events.is_file() and gif.is_file()
    assert f"wrote {events}" in r.err and f"wrote {gif}" in r.err
    assert r.json()["failed"] is False  # stdout is still only the JSON


def test_sweep_names_every_report_file(cli: Runner, tmp_path: Path) -> None:
    out = tmp_path / "out"
    r = cli("sweep", "smoke", "--quick", "--workers", "1", "--db", tmp_path / "s.sqlite",
            "--out", out, "--json")  # fmt: skip
    assert r.code == 0, r.err
    named = {Path(m) for m in re.findall(r"^wrote (\S+)", r.err, flags=re.M)}
    on_disk = {p for p in out.iterdir() if p.is_file()}
    assert on_disk and named == on_disk  # smoke.csv, smoke_runs.csv, ... reproduction.md
    # no terminal under the test: the progress is plain lines, the last one at the end
    assert re.search(r"^smoke: 6/6 runs \(100%\), .*runs/(s|min), elapsed \d+m\d\ds, ETA", r.err,
                     flags=re.M)  # fmt: skip


def test_line_progress_prints_done_planned_rate_and_eta() -> None:
    from bench.experiments.progress import LineProgress

    buf = io.StringIO()
    with LineProgress(every_s=0.02, unit="runs", stream=buf) as bar:
        job = bar.add_task("fig5", total=10, completed=2, failed=0)
        bar.update(job, advance=2, failed=1)
        cap = time.monotonic() + 900  # until two ticks were printed; a hang cap only
        while len(buf.getvalue().splitlines()) < 2 and time.monotonic() < cap:
            time.sleep(0.01)
    lines = buf.getvalue().splitlines()
    assert len(lines) >= 3  # ticks while open, and the last line on exit
    last = lines[-1]
    assert re.fullmatch(
        r"fig5: 4/10 runs \(40%\), [\d.]+ runs/(s|min), elapsed \d+m\d\ds, ETA \d+m\d\ds, 1 failed",
        last,
    ), last


def test_progress_without_a_terminal_is_lines(capsys: pytest.CaptureFixture[str]) -> None:
    from bench.experiments.progress import LineProgress
    from bench.experiments.runner import make_progress

    assert isinstance(make_progress(True), LineProgress)  # stderr is captured: not a TTY
    assert not isinstance(make_progress(False), LineProgress)


def test_tables_in_a_pipe_are_not_cut(cli: Runner, monkeypatch: pytest.MonkeyPatch) -> None:
    from bench.cli.common import console
    from bench.experiments.sweeps import SWEEPS

    monkeypatch.delenv("COLUMNS", raising=False)  # xdist's workers set it; a user's is obeyed
    monkeypatch.setattr(console, "_console", None)  # made afresh for this pipe

    r = cli("sweep", "--list")
    assert r.code == 0
    for desc, _ in SWEEPS.values():
        assert desc in r.out  # each description whole, on one line
    assert max(len(line) for line in r.out.splitlines()) > 80


def test_ctrl_c_on_a_sweep_says_how_to_resume(
    cli: Runner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import bench.experiments.runner as runner

    def interrupted(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(runner, "run_sweep", interrupted)
    db = tmp_path / "s.sqlite"
    r = cli("sweep", "smoke", "--quick", "--db", db, "--no-report")
    assert r.code == 130
    [line] = r.err.splitlines()
    assert line.startswith("interrupted:") and str(db) in line
    assert "rerun the same command" in line and "agvbench sweep smoke --quick" in line


def test_channel_names_its_csv_and_figure(cli: Runner, tmp_path: Path) -> None:
    csv, png = tmp_path / "eta.csv", tmp_path / "fig4.png"
    r = cli("channel", "analytic", "--channels", "60", "--select", "1,2", "--interval", "2",
            "--agents", "2:5", "--csv", csv, "--plot", png, "--json")  # fmt: skip
    assert r.code == 0, r.err
    assert csv.is_file() and png.is_file()
    assert f"wrote {csv} (8 rows)" in r.err and f"wrote {png}" in r.err
