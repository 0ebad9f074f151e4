"""The .map parser against the shipped files and against broken input."""

from __future__ import annotations

import hashlib
from importlib import resources

import pytest

from instances.errors import InputError
from instances.maps import load_map, parse_map, shipped_map, shipped_maps

SHIPPED = {
    "empty-32-32.map": (32, 32, 1024),
    "random-32-32-20.map": (32, 32, 819),
    "room-32-32-4.map": (32, 32, 682),
    "warehouse-20-40-10-2-2.map": (340, 164, 38756),
    "warehouse.map": (35, 21, 635),
}


def test_every_map_is_shipped_with_the_pd_file_and_readme() -> None:
    assert shipped_maps() == sorted(SHIPPED)
    folder = resources.files("instances").joinpath("maps")
    names = {f.name for f in folder.iterdir()}
    assert {"warehouse.map.pd", "README.md"} <= names


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_shipped_map_sizes_and_hash(name: str) -> None:
    gm = shipped_map(name)
    w, h, n_free = SHIPPED[name]
    assert (gm.width, gm.height, len(gm.passable)) == (w, h, n_free)
    raw = resources.files("instances").joinpath("maps", name).read_bytes()
    assert gm.sha256 == hashlib.sha256(raw).hexdigest()


def test_row_zero_is_north_and_x_is_the_column() -> None:
    gm = parse_map("type octile\nheight 2\nwidth 3\nmap\n..@\nT.G\n")
    assert gm.blocked == frozenset({(2, 0), (0, 1)})
    assert gm.passable == [(0, 0), (1, 0), (1, 1), (2, 1)]


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("height 2\nwidth 2\n", "no 'map' line"),
        ("height 2\nwidth 2\nmap\n..\n", "2 rows announced"),
        ("height 2\nwidth 2\nmap\n..\n...\n", "row 1 has 3 cells"),
        ("height 2\nwidth 2\nmap\n..\n.x\n", "unknown cell 'x' at row 1, col 1"),
        ("height two\nwidth 2\nmap\n..\n..\n", "height N"),
        ("height 2\nwidth 2 3\nmap\n..\n..\n", "bad header line 2"),
    ],
)
def test_bad_maps_name_the_problem(text: str, match: str) -> None:
    with pytest.raises(InputError, match=match) as info:
        parse_map(text)
    assert info.value.field == "map"


def test_missing_file_is_an_input_error(tmp_path) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(InputError, match="cannot read map"):
        load_map(tmp_path / "nope.map")
