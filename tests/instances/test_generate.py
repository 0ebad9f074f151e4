"""Generator determinism, K-independence, and the shipped sets with their manifests."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from instances import build_sets
from instances.evaluate import evaluate
from instances.generate import config_for, generate
from instances.greedy import greedy_plan
from instances.io import instance_to_dict, instance_to_json, load_instance

SETS = build_sets.SETS_DIR


def _manifest(name: str) -> dict[str, Any]:
    return json.loads((SETS / name / "manifest.json").read_text())


def _floor_and_tasks(d: dict[str, Any]) -> dict[str, Any]:
    return {
        k: d[k] for k in ("width", "height", "layout", "stations", "resupply", "batches", "params")
    }


# ------------------------------------------------------------------ determinism
@pytest.mark.parametrize("preset", ["small", "paper"])
def test_same_seed_same_bytes(preset: str) -> None:
    cfg = config_for(preset, seed=7, agents=3)  # type: ignore[arg-type]
    assert instance_to_json(generate(cfg)) == instance_to_json(generate(cfg))


def test_different_seed_different_tasks() -> None:
    a = instance_to_dict(generate(config_for("paper", seed=0)))
    b = instance_to_dict(generate(config_for("paper", seed=1)))
    assert a["batches"] != b["batches"]


@pytest.mark.parametrize("file", ["small/small-s1-k3-m8.json", "paper/paper-s2-k40.json"])
def test_shipped_file_regenerates_byte_identically(file: str) -> None:
    set_name, fname = file.split("/")
    entry = next(e for e in build_sets.SETS[set_name]() if e.file == fname)
    assert build_sets.render(entry) == (SETS / file).read_text(encoding="utf-8")


# ------------------------------------------------------------------ K-independence
@given(seed=st.integers(0, 10_000), k1=st.integers(1, 6), k2=st.integers(1, 6))
@settings(max_examples=10)
def test_other_fleet_same_floor_and_tasks(seed: int, k1: int, k2: int) -> None:
    a = instance_to_dict(generate(config_for("small", seed=seed, agents=k1, lines=4)))
    b = instance_to_dict(generate(config_for("small", seed=seed, agents=k2, lines=4)))
    assert _floor_and_tasks(a) == _floor_and_tasks(b)
    small, big = sorted((a["agents"], b["agents"]), key=len)
    assert big[: len(small)] == small  # fleets are nested


def test_shipped_paper_sets_differ_only_in_fleet() -> None:
    for seed in (0, 4):
        files = [SETS / "paper" / f"paper-s{seed}-k{k}.json" for k in (2, 60, 100)]
        ds = [json.loads(f.read_text()) for f in files]
        assert all(_floor_and_tasks(d) == _floor_and_tasks(ds[0]) for d in ds)
        assert [len(d["agents"]) for d in ds] == [2, 60, 100]


def test_reference_fleet_meets_every_deadline() -> None:
    """Deadlines come from a greedy run on the first ``deadline_ref_agents`` AGVs."""
    for f in ("small/small-s0-k4-m12.json", "paper/paper-s3-k10.json"):
        inst = load_instance(SETS / f)
        ref = inst.with_agents(inst.agents[: inst.meta["generator"]["deadline_ref_agents"]])  # type: ignore[index]
        sched = evaluate(ref, greedy_plan(ref))
        assert sched.feasible and sched.total_tardiness == 0


# ------------------------------------------------------------------ the shipped sets
@pytest.mark.parametrize(
    ("name", "count", "preset"),
    [("small", 18, "small"), ("medium", 40, "small"), ("paper", 50, "paper")],
)
def test_manifest_lists_every_file_with_its_hash(name: str, count: int, preset: str) -> None:
    man = _manifest(name)
    assert man["format"] == "agvbench-set-manifest" and man["set"] == name
    assert man["command"] == f"agvbench generate-set --set {name}"
    rows = man["files"]
    on_disk = [p.name for p in build_sets.instance_files(SETS / name)]
    assert sorted(r["file"] for r in rows) == on_disk
    assert len(rows) == count
    for r in rows:
        data = (SETS / name / r["file"]).read_bytes()
        assert hashlib.sha256(data).hexdigest() == r["sha256"], r["file"]
        assert r["command"].startswith(f"agvbench generate --preset {preset} ")


def test_small_set_grid() -> None:
    rows = _manifest("small")["files"]
    combos = {(r["seed"], r["agents"], r["tasks"]) for r in rows}
    assert combos == {(s, k, m) for s in (0, 1) for k in (2, 3, 4) for m in (4, 8, 12)}
    for r in rows:
        assert r["config"]["batches"] == 1 and r["config"]["tasks_per_line"] == 2


def test_paper_set_grid() -> None:
    rows = _manifest("paper")["files"]
    combos = {(r["seed"], r["agents"]) for r in rows}
    assert combos == {(s, k) for s in range(5) for k in build_sets.PAPER_AGENTS}
    assert {r["tasks"] for r in rows} == {240}


@pytest.mark.parametrize("name", ["small", "paper"])
def test_every_shipped_file_loads_with_manifest_sizes(name: str) -> None:
    for r in _manifest(name)["files"]:
        inst = load_instance(SETS / name / r["file"])
        assert (inst.n_agents, inst.n_tasks) == (r["agents"], r["tasks"])
        assert inst.name == r["file"].removesuffix(".json")


def test_build_writes_the_same_set_elsewhere(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    few = build_sets.small_entries()[:2]
    monkeypatch.setitem(build_sets.SETS, "small", lambda: few)
    build_sets.build("small", tmp_path)
    for e in few:
        assert (tmp_path / "small" / e.file).read_bytes() == (SETS / "small" / e.file).read_bytes()
    assert build_sets.check("small", tmp_path) == []
    (tmp_path / "small" / few[0].file).write_text("{}")
    assert any("differs" in p for p in build_sets.check("small", tmp_path))


@pytest.mark.parametrize("agents", [77, 78, 79, 80, 100, 160])
def test_start_cells_beyond_the_free_cells_wrap(agents: int) -> None:
    """The start-cell rule past the free cells (issue 25; docs/model.md section 9): the paper
    floor has 78 free non-resupply cells; the first 78 AGVs take distinct ones (every one of
    them), AGV k >= 78 starts on the cell of AGV k - 78, so a cell holds floor(K / 78) or
    ceil(K / 78) AGVs and the fleet of K stays nested in the fleet of K + 1."""
    inst = generate(config_for("paper", agents=agents, seed=4))
    busy = {s.cell for s in inst.stations} | set(inst.resupply) | set(inst.blocked)
    free = {(x, y) for x in range(10) for y in range(10)} - busy
    assert len(free) == 78
    starts = [a.start for a in inst.agents]
    assert set(starts[:78]) == (free if agents >= 78 else set(starts))
    assert len(set(starts[:78])) == min(agents, 78)
    assert all(starts[k] == starts[k - 78] for k in range(78, agents))
    per_cell = [starts.count(c) for c in set(starts)]
    assert min(per_cell) >= agents // 78 and max(per_cell) == -(-agents // 78)
    bigger = generate(config_for("paper", agents=agents + 1, seed=4))
    assert [a.start for a in bigger.agents[:agents]] == starts
