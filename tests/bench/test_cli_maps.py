"""``agvbench generate --map FILE.map [--stations FILE]``: map floors from the command line,
the shipped set's commands, and one-line errors (exit 2) for maps the layout cannot use."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from instances.io import load_instance
from tests.bench.conftest import SETS, Runner, assert_one_line_error


def _map(tmp: Path, name: str, rows: list[str]) -> Path:
    p = tmp / name
    p.write_text(f"type octile\nheight {len(rows)}\nwidth {len(rows[0])}\nmap\n" + "\n".join(rows))
    return p


def test_manifest_command_reproduces_a_map_file(cli: Runner, tmp_path: Path) -> None:
    man = json.loads((SETS / "maps" / "manifest.json").read_text())
    row = next(r for r in man["files"] if r["file"] == "room-32-32-4-s1-k30.json")
    argv = row["command"].split()[1:]
    assert "--map" in argv
    argv[argv.index("-o") + 1] = str(tmp_path / "x.json")
    assert cli(*argv).code == 0
    assert (tmp_path / "x.json").read_bytes() == (SETS / "maps" / row["file"]).read_bytes()


def test_generate_on_a_map_records_its_name_and_hash(cli: Runner, tmp_path: Path) -> None:
    import hashlib

    from instances.maps import shipped_map

    out = tmp_path / "w.json"
    r = cli("generate", "--map", "warehouse.map", "--agents", "4", "--seed", "2", "-o", out)
    assert r.code == 0, r.err
    inst = load_instance(out)
    assert (inst.width, inst.height, inst.name) == (35, 21, "warehouse-s2-k4")
    gm = shipped_map("warehouse.map")
    meta = inst.meta["map"]
    assert meta["name"] == "warehouse" and meta["sha256"] == gm.sha256  # type: ignore[index]
    raw = (Path(__file__).parents[2] / "instances" / "maps" / "warehouse.map").read_bytes()
    assert gm.sha256 == hashlib.sha256(raw).hexdigest()


def test_generate_with_a_station_file(cli: Runner, tmp_path: Path) -> None:
    grid = _map(tmp_path, "g.map", ["........"] * 6)
    spec = tmp_path / "st.txt"
    spec.write_text("0 1 1\n1 4 1\n2 6 4\nR 0 5\n")
    out = tmp_path / "s.json"
    r = cli("generate", "--preset", "small", "--map", grid, "--stations", spec, "-o", out)
    assert r.code == 0, r.err
    assert [s.cell for s in load_instance(out).stations] == [(1, 1), (4, 1), (6, 4)]


@pytest.mark.parametrize(
    ("rows", "extra", "field"),
    [
        (["......"] * 3, [], "map: tiny: cannot place station"),
        (["....@...."] * 3, ["--preset", "small"], "passable cells are not connected"),
    ],
)
def test_unusable_maps_are_one_line_exit_2(
    cli: Runner, tmp_path: Path, rows: list[str], extra: list[str], field: str
) -> None:
    r = cli("generate", "--map", _map(tmp_path, "tiny.map", rows), *extra)
    assert_one_line_error(r, field)


@pytest.mark.parametrize(
    ("argv", "field"),
    [
        (["--map", "nope.map"], "cannot read map"),
        (["--map", "room-32-32-4.map", "--width", "10"], "width"),
        (["--map", "room-32-32-4.map", "--blocked", "2"], "--blocked"),
        (["--stations", "x.txt"], "needs a map"),
        (["--deadline-slack", "inf"], "finite"),
        (["--deadline-slack", "nan"], "finite"),
    ],
)
def test_bad_map_flags_are_one_line_exit_2(cli: Runner, argv: list[str], field: str) -> None:
    assert_one_line_error(cli("generate", *argv), field)
