"""Reference files of the shipped sets: every stored plan is valid and has the stored makespan;
a rebuild only ever improves an entry."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from bench.references import load_references, merge, plan_path
from tests.bench.conftest import SETS, Runner

WITH_REFS = [d.name for d in sorted(SETS.iterdir()) if (d / "references.json").is_file()]
# one case per referenced instance (about 110): parallel workers share them out evenly
ENTRIES = [(s, name) for s in WITH_REFS for name in load_references(SETS / s)]


@pytest.mark.parametrize("set_name", WITH_REFS)
def test_every_set_has_reference_entries(set_name: str) -> None:
    assert load_references(SETS / set_name), f"{SETS / set_name}/references.json has no entries"


@pytest.mark.parametrize(("set_name", "name"), ENTRIES)
def test_every_reference_plan_validates_to_its_makespan(
    cli: Runner, set_name: str, name: str
) -> None:
    set_dir = SETS / set_name
    e = load_references(set_dir)[name]
    assert e["status"] in ("optimal", "bounded")
    assert e["lower_bound"] is not None and e["lower_bound"] <= e["best_makespan"], name
    assert (e["status"] == "optimal") == (e["lower_bound"] == e["best_makespan"]), name
    r = cli("validate", set_dir / f"{name}.json", "--plan", plan_path(set_dir, name))
    assert r.code == 0, (name, r.out, r.err)
    found = re.search(r"makespan (\d+)", r.out)
    assert found is not None and int(found.group(1)) == e["best_makespan"], (name, r.out)


def _run(makespan: int | None, bound: int | None) -> dict[str, object]:
    return {
        "instance": "x",
        "makespan": makespan,
        "bound": bound,
        "plan": None if makespan is None else "{}",
        "method": "m",
        "bound_method": "b",
        "runtime_s": 1.0,
        "threads": 2,
    }


def test_merge_only_improves() -> None:
    entry, changed = merge(None, _run(50, 40), "v1")
    assert entry["best_makespan"] == 50 and entry["lower_bound"] == 40 and len(changed) == 2
    assert entry["status"] == "bounded"
    same, changed = merge(entry, _run(52, 39), "v2")  # worse both ways: nothing changes
    assert same == entry and changed == []
    better, changed = merge(entry, _run(48, 48), "v3")
    assert better["best_makespan"] == 48 and better["lower_bound"] == 48
    assert better["status"] == "optimal"
    assert better["plan_provenance"]["versions"] == {"agvbench": "v3"}
    kept, changed = merge(better, _run(None, 30), "v4")  # a run without a plan keeps the plan
    assert kept["best_makespan"] == 48 and changed == []


def test_a_bound_only_update_keeps_the_plans_provenance() -> None:
    entry, _ = merge(None, _run(50, 40), "v1")
    run = {**_run(51, 45), "runtime_s": 9.0, "threads": 4, "versions": {"agvbench": "v2"}}
    run["budget"] = {"work": 30.0}
    out, changed = merge(entry, run, "v2")
    assert changed == ["lower_bound 40 -> 45"] and out["best_makespan"] == 50
    assert out["plan_provenance"] == entry["plan_provenance"]  # the plan's run, untouched
    bound = out["bound_provenance"]
    assert bound["runtime_s"] == 9.0 and bound["threads"] == 4 and bound["method"] == "b"
    assert bound["versions"] == {"agvbench": "v2"} and bound["budget"] == {"work": 30.0}


def test_shipped_entries_name_both_provenances() -> None:
    from bench.references import PROVENANCE

    for set_name in WITH_REFS:
        for name, e in load_references(SETS / set_name).items():
            for side in ("plan_provenance", "bound_provenance"):
                assert set(PROVENANCE) <= set(e[side]), (set_name, name, side)
                assert e[side]["versions"]["agvbench"], (set_name, name, side)


def test_regenerate_replaces_the_provenance_of_a_matching_side() -> None:
    entry, _ = merge(None, _run(50, 40), "v1")
    same, changed = merge(entry, _run(50, 39), "v2", regenerate=True)
    assert same["plan_provenance"]["versions"] == {"agvbench": "v2"} and len(changed) == 1
    assert same["bound_provenance"] == entry["bound_provenance"]  # 39 < 40: not this run's
    assert same["best_makespan"] == 50 and same["lower_bound"] == 40


def test_build_refuses_a_dirty_tree(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    import bench.references as refs
    from bench.experiments.store import Store
    from bench.reference_sets import build_references
    from instances.errors import InputError

    monkeypatch.setattr(refs, "code_version", lambda: "abc1234-dirty")
    with Store(tmp_path / "r.sqlite") as store, pytest.raises(InputError) as err:
        build_references("small", store, progress=False)
    assert err.value.field == "--allow-dirty"


def test_references_cli_rejects_bad_input(cli: Runner, tmp_path: Path) -> None:
    from tests.bench.conftest import assert_one_line_error

    assert_one_line_error(cli("references", "nope", "--db", tmp_path / "r.sqlite"), "SET")
    assert_one_line_error(cli("references", "small", "--time-limit", "0"), "--time-limit")


def test_specs_skip_optimal_entries_and_key_the_polish_start() -> None:
    from bench.reference_sets import specs
    from instances.io import read_json

    set_dir = SETS / "paper"
    open_entries = {n for n, e in load_references(set_dir).items() if e["status"] != "optimal"}
    planned = specs(set_dir, 1.0, 1, {"steps": 2, "restarts": 1, "time_limit": 1.0})
    assert {s.point["instance"] for s in planned} == open_entries
    for s in planned:
        start = s.config["polish"]["start"]
        name = s.point["instance"]
        assert start is not None and read_json(plan_path(set_dir, name))["instance"] == name
