"""bench.config_file: TOML/YAML config files, dotted overrides and their merge."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st
from pydantic import BaseModel, ConfigDict, Field

from bench import config_file as cf
from instances.errors import InputError

KEYS = st.text("abcxyz_", min_size=1, max_size=4)
LEAVES = st.one_of(st.integers(-5, 5), st.booleans(), st.text("ab", max_size=3))
TREES = st.recursive(
    LEAVES, lambda kids: st.dictionaries(KEYS, kids, min_size=1, max_size=3), max_leaves=8
).filter(lambda t: isinstance(t, dict))


@given(TREES)
def test_flatten_then_nest_is_the_tree(tree: dict[str, Any]) -> None:
    assert cf.nest(cf.flatten(tree)) == tree


@given(TREES, TREES)
def test_merge_keeps_every_override_and_the_rest_of_the_base(
    base: dict[str, Any], over: dict[str, Any]
) -> None:
    merged = cf.flatten(cf.merge(base, over))
    for path, value in cf.flatten(over).items():
        assert merged[path] == value
    for path, value in cf.flatten(base).items():
        if not any(
            path == p or path.startswith(p + ".") or p.startswith(path + ".")
            for p in cf.flatten(over)
        ):
            assert merged[path] == value


def test_set_path_through_a_value_is_an_error() -> None:
    tree: dict[str, Any] = {"planner": 3}
    with pytest.raises(InputError, match="planner is a value"):
        cf.set_path(tree, "planner.radius", 2)


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("3", 3),
        ("-2", -2),
        ("0.5", 0.5),
        ("true", True),
        ('"x y"', "x y"),
        ("comm", "comm"),
        ("a.npz", "a.npz"),
        ("[1, 2]", [1, 2]),
        ("1e3", 1000.0),
        ("", ""),
    ],
)
def test_parse_value_reads_toml_literals(text: str, value: Any) -> None:
    assert cf.parse_value(text) == value


class Inner(BaseModel):
    model_config = ConfigDict(extra="forbid")
    radius: int = Field(2, ge=0, le=64)


class Outer(BaseModel):
    model_config = ConfigDict(extra="forbid")
    seed: int = 0
    planner: Inner = Field(default_factory=Inner)


def test_load_toml_and_yaml_give_the_same_tree(tmp_path: Path) -> None:
    toml = tmp_path / "c.toml"
    toml.write_text("seed = 4\n[planner]\nradius = 3\n")
    yml = tmp_path / "c.yaml"
    yml.write_text("seed: 4\nplanner:\n  radius: 3\n")
    assert cf.load(toml) == cf.load(yml) == {"seed": 4, "planner": {"radius": 3}}
    cfg = cf.validate(Outer, cf.merge(cf.load(toml), cf.nest({"planner.radius": 5})))
    assert (cfg.seed, cfg.planner.radius) == (4, 5)


@pytest.mark.parametrize(
    ("name", "text", "match"),
    [
        ("c.toml", "seed = \n", "c.toml"),
        ("c.yaml", "- 1\n- 2\n", "top level must be a table"),
        ("c.json", "{}", "ends in .toml"),
        ("c.yaml", "a: [\n", "c.yaml"),
    ],
)
def test_a_bad_file_is_one_line_naming_it(tmp_path: Path, name: str, text: str, match: str) -> None:
    p = tmp_path / name
    p.write_text(text)
    with pytest.raises(InputError, match=match) as e:
        cf.load(p)
    assert "\n" not in e.value.one_line()


def test_missing_file_names_it(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="no such file"):
        cf.load(tmp_path / "none.toml")


def test_validate_names_the_source_and_dotted_key() -> None:
    with pytest.raises(InputError) as e:
        cf.validate(Outer, {"planner": {"radius": 99}}, "c.toml")
    assert e.value.one_line().startswith("c.toml: planner.radius: ")
    with pytest.raises(InputError) as e:
        cf.validate(Outer, {"planner": {"radios": 1}}, "c.toml")
    assert e.value.one_line().startswith("c.toml: planner.radios: Extra inputs")
    assert e.value.field == "planner.radios"


def test_an_error_names_the_file_only_for_a_key_of_the_file() -> None:
    err = cf.from_file(
        InputError("bad", field="planner.radius"), "c.toml", {"planner": {"radius": 9}}
    )
    assert err.one_line() == "c.toml: planner.radius: bad"
    err = cf.from_file(InputError("bad", field="seed"), "c.toml", {"planner": {"radius": 9}})
    assert err.one_line() == "seed: bad"
