"""A user's experiment file, with no edit to the package: 2 instances x 2 methods (one a
plugin whose own parameters the file sets) x 3 seeds runs, reports from the store alone,
resumes after ``kill -9`` and runs on the Dask backend with the same results."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from bench.experiments.store import Store
from instances.errors import InputError
from tests.bench.conftest import SETS, Runner, assert_one_line_error

PLUGIN = '''"""A user's solver with its own parameters (the experiment file sets them)."""
import time
from dataclasses import replace

from pydantic import BaseModel, ConfigDict, Field

from heuristics.sa import SAParams, solve_sa


class BiasParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    bias: float = Field(1.0, ge=0.0)
    iterations: int = Field(100, ge=1)
    hold_s: float = Field(0.0, ge=0.0)  # a pause per run (the kill -9 test's)


def solve(inst, params: BiasParams, rng):
    time.sleep(params.hold_s)
    sa = SAParams(iterations=params.iterations, removal_bias=params.bias, time_limit=None)
    res = solve_sa(inst, sa, rng)
    return replace(res, stats=res.stats.with_extra(bias=params.bias))
'''

EXPERIMENT = """
name = "user_exp"
title = "greedy against a biased SA plugin"
metrics = ["makespan", "valid", "stat_bias"]

[[block]]
kind = "solve"
seeds = [0, 1, 2]

[[block.axis]]
name = "instance"
[block.axis.variants]
shipped = {{ instance = {{ file = "mine.json" }} }}
generated = {{ instance = {{ preset = "small", agents = 3, lines = 3, seed = 5 }} }}

[[block.axis]]
name = "method"
[block.axis.variants]
greedy = {{ method = "greedy" }}
biased = {{ method = "bias_solver:solve", params = {{ {params} }} }}
"""
PARAMS = "bias = 2.0, iterations = 300"


def _project(tmp: Path, params: str = PARAMS) -> Path:
    """A user's directory: the plugin, an instance file and the experiment file."""
    (tmp / "bias_solver.py").write_text(PLUGIN)
    shutil.copy(SETS / "small" / "small-s0-k2-m8.json", tmp / "mine.json")
    path = tmp / "exp.toml"
    path.write_text(EXPERIMENT.format(params=params))
    return path


@pytest.fixture
def project(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    return _project(tmp_path)


def _results(db: Path) -> dict[tuple[str, int], dict[str, Any]]:
    """Metrics (timings and versions left out) by (point, seed)."""
    with Store(db, readonly=True) as st:
        rows = st.sweep_rows("user_exp", "full")
    return {
        (json.dumps(p, sort_keys=True), r.seed): {
            k: v for k, v in r.metrics.items() if not k.endswith("_s") and k != "versions"
        }
        for p, r in rows
    }


def test_a_user_experiment_runs_resumes_and_reports(cli: Runner, project: Path) -> None:
    db, out = project.parent / "r.sqlite", project.parent / "report"
    r = cli("sweep", "--config", project, "--workers", "1", "--db", db, "--out", out, "--json")
    assert r.code == 0, r.err
    assert r.json() == {"planned": 12, "done": 12, "new": 12, "failed": 0}
    res = _results(db)
    assert len(res) == 12
    biased = [m for (p, _), m in res.items() if '"method": "biased"' in p]
    assert len(biased) == 6 and all(m["stat_bias"] == 2.0 and m["valid"] for m in biased)
    assert {m["n_tasks"] for m in res.values()} == {8, 6}  # the file and the generated one
    again = cli("sweep", "--config", project, "--workers", "1", "--db", db, "--no-report", "--json")
    assert again.json()["new"] == 0
    # the report reads the store alone: the experiment file and the plugin may be gone
    (project.parent / "bias_solver.py").unlink()
    project.unlink()
    rep = cli("report", "--db", db, "--out", project.parent / "again")
    assert rep.code == 0, rep.err
    table = (project.parent / "again" / "user_exp.md").read_text()
    assert table == (out / "user_exp.md").read_text()
    for label in ("shipped", "generated", "greedy", "biased"):
        assert f"| {label}" in table


@pytest.mark.parametrize(
    ("params", "needles"),
    [
        ("bias = 2.0, bogus = 1", ["params", "bogus"]),
        ("bias = -1.0", ["params.bias"]),
    ],
)
def test_a_wrong_plugin_parameter_is_one_line_before_any_run(
    cli: Runner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, params: str, needles: list[str]
) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    path = _project(tmp_path, params)
    db = tmp_path / "r.sqlite"
    assert_one_line_error(cli("sweep", "--config", path, "--db", db), *needles)
    assert not db.exists()


def test_the_user_experiment_on_dask_matches_the_local_run(cli: Runner, project: Path) -> None:
    distributed = pytest.importorskip("distributed")
    local, dask = project.parent / "local.sqlite", project.parent / "dask.sqlite"
    args = ("sweep", "--config", project, "--no-report", "--json")
    assert cli(*args, "--workers", "1", "--db", local).code == 0
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
    ) as cluster:
        r = cli(*args, "--scheduler", cluster.scheduler_address, "--db", dask)
    assert r.code == 0, r.err
    assert r.json() == {"planned": 12, "done": 12, "new": 12, "failed": 0}
    assert _results(dask) == _results(local)


@pytest.mark.slow
def test_the_user_experiment_resumes_after_kill_9(tmp_path: Path) -> None:
    """The sweep is killed (SIGKILL, its whole process group) after some runs finished; the
    same command then runs only the rest and keeps the finished rows as they were."""
    path = _project(tmp_path, PARAMS + ", hold_s = 0.5")
    db = tmp_path / "r.sqlite"
    cmd = [sys.executable, "-m", "bench.cli", "sweep", "--config", str(path), "--db", str(db)]
    cmd += ["--workers", "1", "--no-report", "--json"]
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
    proc = subprocess.Popen(cmd, cwd=tmp_path, env=env, start_new_session=True)
    try:
        _wait_for_runs(db, proc, at_least=7)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    finished = _done(db)
    assert 7 <= len(finished) < 12, "the sweep ended before it could be killed"
    resumed = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr
    summary = json.loads(resumed.stdout.strip().splitlines()[-1])
    rows = _done(db)
    assert summary == {"planned": 12, "done": 12, "new": 12 - len(finished), "failed": 0}
    assert len(rows) == 12 and all(rows[k] == t for k, t in finished.items())  # kept


def _done(db: Path) -> dict[str, float | None]:
    """The finished runs of the store: key -> finish time ({} while it is being made)."""
    try:
        with Store(db, readonly=True) as st:
            return {r.key: r.finished for r in st.rows() if r.status == "done"}
    except InputError:  # the sweep has not written the store's tables yet
        return {}


def _wait_for_runs(db: Path, proc: subprocess.Popen[bytes], at_least: int) -> None:
    """Return once ``at_least`` runs are finished in the store."""
    deadline = time.monotonic() + 900  # a safety cap only: the test asserts no timing
    while time.monotonic() < deadline and proc.poll() is None:
        if db.exists() and len(_done(db)) >= at_least:
            return
        time.sleep(0.05)
    pytest.fail(f"the sweep stopped or stalled (exit {proc.poll()})")
