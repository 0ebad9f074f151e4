"""Experiment files (bench/experiments/files.py): the format, its errors, the one compact form
of a run's settings, and the named sweeps shipped as files planning the runs they planned in
code (so stored runs are reused)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bench.experiments import files
from bench.experiments.canonical import sim_config, sim_dump
from bench.experiments.plan import expand
from bench.experiments.sweeps import SWEEPS, get_sweep
from instances.errors import InputError
from tests.bench.conftest import EXAMPLES, Runner, assert_one_line_error

SA_QUICK = {"mrta": "sa", "mrta_iterations": 100, "mrta_time_limit": 60.0}
SA_FULL = {"mrta": "sa", "mrta_time_limit": 60.0}
EVERYONE = {"C": 60, "S": 2, "D": 2, "downlink": "all"}


def _config(name: str, quick: bool, **point: Any) -> dict[str, Any]:
    found = [s for s in expand(get_sweep(name, quick)) if s.point == point and s.seed == 0]
    assert found and all(s.key == found[0].key for s in found), (name, point)
    return found[0].config  # a verdict block repeats grid runs: the same run, one key


def test_named_files_carry_the_configs_the_code_planned() -> None:
    """The run configs (so the run keys) of the sweeps once written in Python, literally."""
    paper = {"preset": "paper", "agents": 60}
    assert _config("fig5", False, scheme="comm sigma=0.1 S=2", K=60) == {
        "instance": paper,
        "sim": {**SA_FULL, "scheme": "comm", "sigma": 0.1, "select": 2},
    }
    assert _config("fig7", True, scheme="comm", extra="downlink=all", S=2, K=60) == {
        "instance": paper,
        "sim": {**SA_QUICK, "scheme": "comm", "channel": EVERYONE},
    }
    assert _config("fig6", True, scheme="comm", D=5) == {
        "instance": paper,
        "sim": {**SA_QUICK, "scheme": "comm", "channel": {"C": 1, "S": 1, "D": 5}},
    }
    assert _config("fig4", True, panel="bc", S=2, K=72) == {
        "channel": {"C": 60, "D": 2, "S": 2},
        "agents": 72,
        "mc_slots": 2000,
    }
    assert _config("channel", True, scheme="comm C=60,D=2,S=1", K=30) == _config(
        "fig7", True, scheme="comm", S=1, K=30
    )
    assert _config("smoke", True, K=10) == {"instance": {"preset": "paper", "agents": 10}}
    greedy = [s.config for s in expand(get_sweep("fig8", True, mrta="greedy"))]
    assert all(c["sim"]["mrta"] == "greedy" and "mrta_time_limit" not in c["sim"] for c in greedy)


def test_the_legacy_mode_key_is_gone_from_the_named_sweeps() -> None:
    """fig6's tdma and silent bands name the model (the one change of run keys)."""
    bands = {s.point["scheme"]: s.config["sim"].get("channel") for s in expand(get_sweep("fig6"))}
    assert bands["comm tdma"] == {"model": "tdma", "D": 150}
    assert bands["comm silent"] == {"model": "silent"}
    text = "".join(p.read_text() for p in files.NAMED_DIR.glob("*.toml"))
    assert "mode =" not in text and "sim." not in text.replace('"sim.channel', "")


def test_every_named_sweep_is_a_shipped_file() -> None:
    assert [n for n in SWEEPS if n != "sensitivity"] == files.named_names()
    for name in files.named_names():
        assert files.header(files.named_file(name)).name == name


def test_quick_full_tables_and_parameters_resolve() -> None:
    doc = {"a": {"quick": 1, "full": 2}, "b": {"quick": 3}, "c": ["x{p}", "{p}"], "d": {"e": 1}}
    assert files.resolve(doc, True, {"p": 5}) == {"a": 1, "b": 3, "c": ["x5", 5], "d": {"e": 1}}
    assert files.resolve(doc, False, {"p": "q"}) == {"a": 2, "c": ["xq", "q"], "d": {"e": 1}}


@st.composite
def _settings(draw: st.DrawFn) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if draw(st.booleans()):
        out["scheme"] = draw(st.sampled_from(["uncontrolled", "local", "comm"]))
    if draw(st.booleans()):
        out["radius"] = draw(st.integers(0, 5))
    if draw(st.booleans()):
        out["mrta_time_limit"] = draw(st.sampled_from([1, 2.5, 60.0]))
    if draw(st.booleans()):
        out["physics"] = draw(st.sampled_from(["paper", "strict"]))
    if draw(st.booleans()):
        c = draw(st.integers(1, 8))
        out["channel"] = {"C": c, "S": draw(st.integers(1, c)), "D": draw(st.integers(1, 9))}
    return out


_PART = {"scheme": "planner", "radius": "planner", "mrta_time_limit": "assignment"}


@settings(max_examples=40, deadline=None)
@given(flat=_settings())
def test_one_compact_form_whatever_the_spelling(flat: dict[str, Any]) -> None:
    """Flat fields, part tables, a spec string or long channel keys: one dump (one run key);
    the dump reads back to the same settings, and dumping again changes nothing."""
    parts: dict[str, Any] = {}
    for k, v in flat.items():
        if k in _PART:
            parts.setdefault(_PART[k], {})[k] = v
        elif k == "channel":
            parts["channel"] = ",".join(f"{a}={b}" for a, b in v.items())
        else:
            parts.setdefault("floor", {})[k] = v
    dump = sim_dump(sim_config(flat))
    assert sim_dump(sim_config(parts)) == dump
    assert sim_config(dump) == sim_config(flat)
    assert sim_dump(sim_config(dump)) == dump
    if "mrta_time_limit" in flat:
        assert isinstance(dump["mrta_time_limit"], float)  # 1 and 1.0 are one run


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "e.toml"
    path.write_text(text)
    return path


GOOD = """
name = "e"
metrics = ["makespan"]
[[block]]
kind = "episode"
seeds = 2
base.instance = { preset = "small", agents = 2, lines = 2, seed = 1 }
base.sim = { mrta = "greedy" }
[[block.axis]]
name = "r"
values = [1, 2]
paths = ["sim.planner.radius"]
"""


def test_a_file_plans_its_grid(tmp_path: Path) -> None:
    sweep = files.load(_write(tmp_path, GOOD))
    specs = expand(sweep)
    assert [(s.point, s.seed) for s in specs] == [
        ({"r": 1}, 0),
        ({"r": 1}, 1),
        ({"r": 2}, 0),
        ({"r": 2}, 1),
    ]
    assert specs[2].config["sim"] == {"mrta": "greedy", "radius": 2}
    assert sweep.title == "e" and sweep.metrics == ("makespan",)


@pytest.mark.parametrize(
    ("change", "field"),
    [
        (("metrics", "metric"), "metric"),  # an unknown key
        (('kind = "episode"', 'kind = "nope"'), "block.0.kind"),
        (("seeds = 2", "seeds = [-1]"), "block.0.seeds"),
        (('paths = ["sim.planner.radius"]', 'paths = ["sim.planner.radius"]\nrange = 3'), "axis"),
        (("values = [1, 2]", "values = [1, -2]"), "sim.planner.radius"),
        (('sim = { mrta = "greedy" }', "sim = { channel = { S = 2 } }"), "sim.C"),
        (('preset = "small"', 'file = "missing.json"'), "instance.file"),
        (('name = "e"', 'name = "e f"'), "name"),
    ],
)
def test_a_bad_file_is_one_line_naming_the_field(
    cli: Runner, tmp_path: Path, change: tuple[str, str], field: str
) -> None:
    path = _write(tmp_path, GOOD.replace(*change))
    db = tmp_path / "r.sqlite"
    assert_one_line_error(cli("sweep", "--config", path, "--db", db), field)
    assert not db.exists()


def test_not_toml_and_a_named_sweeps_name_are_refused(cli: Runner, tmp_path: Path) -> None:
    assert_one_line_error(cli("sweep", "--config", _write(tmp_path, "name = ")), "--config")
    clash = _write(tmp_path, GOOD.replace('name = "e"', 'name = "fig5"'))
    assert_one_line_error(cli("sweep", "--config", clash), "--config", "fig5")
    assert_one_line_error(cli("sweep", "fig5", "--config", clash), "--config")


def test_the_example_experiment_plans(monkeypatch: pytest.MonkeyPatch) -> None:
    """examples/my_experiment.toml, from its folder (its plugin beside it)."""
    monkeypatch.chdir(EXAMPLES)
    monkeypatch.syspath_prepend(str(EXAMPLES))
    specs = expand(files.load(EXAMPLES / "my_experiment.toml", quick=True))
    assert len(specs) == 2 * 3 * 3 + 3 * 3
    methods = {s.config.get("method") for s in specs}
    assert methods == {"greedy", "sa", "my_assigner:NearestFirst", None}


def test_a_block_like_another_cuts_merges_and_reseeds(tmp_path: Path) -> None:
    text = GOOD.replace('kind = "episode"', 'id = "grid"\nkind = "episode"')
    text += '\n[[block]]\nlike = "grid"\nat = { r = [2] }\nseeds = [7]\npoint = { v = 1 }\n'
    text += 'base = { sim = { scheme = "local" } }\n'
    specs = expand(files.load(_write(tmp_path, text)))
    extra = [s for s in specs if s.point.get("v") == 1]
    assert [(s.point, s.seed) for s in extra] == [({"v": 1, "r": 2}, 7)]
    assert extra[0].config["sim"] == {"mrta": "greedy", "radius": 2, "scheme": "local"}
    assert len(specs) == 5  # the grid itself unchanged
    bad = _write(tmp_path, text.replace('like = "grid"', 'like = "nope"'))
    with pytest.raises(InputError, match="no earlier block has id 'nope'"):
        files.load(bad)
    cut = _write(tmp_path, text.replace("at = { r = [2] }", "at = { q = [2] }"))
    with pytest.raises(InputError, match="no axis 'q'"):
        files.load(cut)
