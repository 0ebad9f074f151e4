"""The runner: failures recorded, reruns skip, and the backend never changes a result."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from bench.experiments.plan import Axis, Block, RunSpec, Sweep, expand
from bench.experiments.runner import execute_one, run_specs, run_sweep
from bench.experiments.store import Store
from bench.versions import versions


def _sweep(bad: bool = False) -> Sweep:
    ks: tuple[Any, ...] = (2, 3, 4, 0) if bad else (2, 3, 4)  # agents=0 fails validation
    return Sweep(
        name="t",
        title="t",
        figure="table",
        metrics=("makespan",),
        blocks=(
            Block(
                "evaluate",
                {"instance": {"preset": "small"}},
                (Axis("K", ks, paths=("instance.agents",)),),
                seeds=(0, 1, 2),
            ),
            Block(
                "greedy",
                {"instance": {"preset": "small", "lines": 4}},
                (Axis("K", (2, 3), paths=("instance.agents",)),),
                seeds=(5, 6),
            ),
        ),
    )


def _results(store: Store) -> dict[str, tuple[str, dict[str, Any]]]:
    """Key -> (status, metrics without timings): what must not depend on the backend."""
    return {
        r.key: (r.status, {k: v for k, v in r.metrics.items() if not k.endswith("_s")})
        for r in store.rows()
    }


def test_failure_is_recorded_and_the_sweep_goes_on(tmp_path: Path) -> None:
    with Store(tmp_path / "f.sqlite") as st:
        summary = run_sweep(_sweep(bad=True), st, workers=1, progress=False)
        assert summary.to_json() == {"planned": 16, "done": 13, "new": 13, "failed": 3}
        failed = [r for r in st.rows() if r.status == "failed"]
        assert len(failed) == 3
        assert all(r.config["instance"]["agents"] == 0 for r in failed)
        assert all("agents" in (r.error or "") and r.metrics == {} for r in failed)
        done = [r for r in st.rows() if r.status == "done"]
        assert all(isinstance(r.metrics["makespan"], int) for r in done)


def test_rerun_skips_finished_runs(tmp_path: Path) -> None:
    with Store(tmp_path / "r.sqlite") as st:
        run_sweep(_sweep(), st, workers=1, progress=False)
        before = {r.key: r.finished for r in st.rows()}
        again = run_sweep(_sweep(), st, workers=1, progress=False)
        assert again.to_json() == {"planned": 13, "done": 13, "new": 0, "failed": 0}
        assert {r.key: r.finished for r in st.rows()} == before


def test_worker_count_does_not_change_results(tmp_path: Path) -> None:
    with Store(tmp_path / "w1.sqlite") as s1, Store(tmp_path / "w2.sqlite") as s2:
        run_sweep(_sweep(bad=True), s1, workers=1, progress=False)
        run_sweep(_sweep(bad=True), s2, workers=2, progress=False)
        r1, r2 = _results(s1), _results(s2)
    assert len(r1) == 16 and r1 == r2


def test_execute_one_never_raises() -> None:
    out = execute_one("k", "no-such-kind", {}, 0)
    assert out.status == "failed" and "no-such-kind" in (out.error or "")
    ok = execute_one("k", "greedy", {"instance": {"preset": "small", "agents": 2}}, 0)
    assert ok.status == "done" and ok.metrics["feasible"] is True


def test_duplicate_specs_run_once(tmp_path: Path) -> None:
    specs = expand(_sweep())
    doubled = specs + [RunSpec(s.kind, s.config, s.seed, {"other": 1}) for s in specs]
    with Store(tmp_path / "d.sqlite") as st:
        summary = run_specs(doubled, st, workers=1, progress=False)
        assert summary.planned == len(specs) == st.count()


def test_dask_local_cluster_matches_local_pool(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    with Store(tmp_path / "pool.sqlite") as sp:
        run_sweep(_sweep(bad=True), sp, workers=2, progress=False)
        pool = _results(sp)
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
        ) as cluster,
        Store(tmp_path / "dask.sqlite") as sd,
    ):
        summary = run_sweep(
            _sweep(bad=True), sd, scheduler=cluster.scheduler_address, progress=False
        )
        dask = _results(sd)
    assert summary.to_json() == {"planned": 16, "done": 13, "new": 13, "failed": 3}
    assert dask == pool


def test_cli_sweep_json_last_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import json

    from bench.cli import main

    args = [
        "sweep",
        "smoke",
        "--quick",
        "--workers",
        "1",
        "--db",
        str(tmp_path / "c.sqlite"),
        "--out",
        str(tmp_path / "out"),
        "--json",
    ]
    assert main(args) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert json.loads(last) == {"planned": 6, "done": 6, "new": 6, "failed": 0}
    assert (tmp_path / "out" / "smoke.csv").is_file() and (tmp_path / "out" / "smoke.png").is_file()
    assert main(args) == 0
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["new"] == 0
    assert main(["sweep", "nope", "--db", str(tmp_path / "c.sqlite")]) == 2


def test_a_worker_that_dies_fails_only_its_run(tmp_path: Path) -> None:
    specs = [RunSpec("probe", {"sleep": 0.05, "offset": i}, i, {"i": i}) for i in range(8)]
    specs.insert(2, RunSpec("probe", {"crash": True, "sleep": 0.02}, 99, {"i": "crash"}))
    with Store(tmp_path / "crash.sqlite") as st:
        summary = run_specs(specs, st, workers=2, progress=False)
        rows = {r.seed: r for r in st.rows()}
    assert summary.to_json() == {"planned": 9, "done": 8, "new": 8, "failed": 1}
    assert rows[99].status == "failed" and "died" in (rows[99].error or "")
    assert all(rows[i].metrics.pop("versions") == versions() for i in range(8))
    assert all(rows[i].metrics == {"value": 3 * i} for i in range(8))


MANY = """
import json, sys
from bench.experiments.runner import run_specs
from bench.experiments.store import Store
from bench.experiments.plan import RunSpec

if __name__ == "__main__":
    specs = [RunSpec("probe", {"offset": i}, i, {"i": i}) for i in range(1200)]
    with Store(sys.argv[1]) as st:
        print(json.dumps(run_specs(specs, st, workers=2, progress=False).to_json()))
"""


def test_many_fast_runs_do_not_stall_the_pool(tmp_path: Path) -> None:
    """More runs than the start-announcement pipe holds (~800 keys) must still finish."""
    import json
    import os
    import signal
    import subprocess
    import sys

    script = tmp_path / "many.py"
    script.write_text(MANY)
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
    proc = subprocess.Popen(
        [sys.executable, str(script), str(tmp_path / "m.sqlite")],
        env=env,
        stdout=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        out, _ = proc.communicate(timeout=900)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        pytest.fail("the pool stalled")
    assert json.loads(out.strip().splitlines()[-1]) == {
        "planned": 1200,
        "done": 1200,
        "new": 1200,
        "failed": 0,
    }


def test_semantics_version_change_reruns_and_says_so(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """A result knows its code: after SEMANTICS_VERSION changes, a resumed sweep plans new
    keys, reruns every run and says how many stored runs it does not reuse."""
    import bench.experiments.keys

    with Store(tmp_path / "v.sqlite") as st:
        first = run_sweep(_sweep(), st, workers=1, progress=False)
        assert first.new == 13
        again = run_sweep(_sweep(), st, workers=1, progress=False)
        assert again.new == 0 and "not reused" not in capsys.readouterr().err
        monkeypatch.setattr(
            bench.experiments.keys,
            "SEMANTICS_VERSION",
            bench.experiments.keys.SEMANTICS_VERSION + 1,
        )
        bumped = run_sweep(_sweep(), st, workers=1, progress=False)
        assert bumped.new == 13
        assert "13 stored runs" in capsys.readouterr().err
        assert st.count() == 26  # the old rows are kept, never mixed into the new plan
        assert len(st.sweep_rows("t", "full")) == 13
