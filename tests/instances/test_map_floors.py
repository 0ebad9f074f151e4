"""Instances on the shipped MovingAI/MAPD maps: the floor is the map's, stations follow the
documented rule, and every shipped map runs a full comm episode delivering every task."""

from __future__ import annotations

import functools
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from instances.errors import InputError
from instances.generate import config_for, generate
from instances.maps import MIN_GAP, removable_cells, shipped_maps
from instances.model import UNREACHABLE, CellKind, Instance


def _passable_from_file(name: str) -> set[tuple[int, int]]:
    """The map's passable cells, read straight from the file (not through instances.maps)."""
    lines = resources.files("instances").joinpath("maps", name).read_text().splitlines()
    grid = lines[lines.index("map") + 1 :]
    return {(x, y) for y, row in enumerate(grid) for x, ch in enumerate(row) if ch in ".GS"}


@functools.cache
def _small_cfg(name: str) -> Instance:
    """A short paper-preset instance on the map (cached: the big map takes ~1 s)."""
    return generate(config_for("paper", map=name, agents=8, lines=6, batches=2))


@pytest.mark.parametrize("name", shipped_maps())
def test_floor_is_the_map_and_stations_reach_each_other(name: str) -> None:
    inst = _small_cfg(name)
    passable = _passable_from_file(name)
    kind = inst.cell_kind
    cells = {(x, y) for y in range(inst.height) for x in range(inst.width)}
    assert set(inst.blocked) == cells - passable
    stations = {s.cell for s in inst.stations}
    assert stations <= passable
    free = {c for c in cells if kind[c[1], c[0]] == CellKind.FREE}
    assert free == passable - stations  # every passable cell is free or a station
    access = [c for cs in inst.access_cells for c in cs]
    assert all(inst.access_cells)
    # one BFS suffices: reachability on an undirected floor is an equivalence
    assert (inst.bfs(access[0])[[inst.flat(b) for b in access]] < UNREACHABLE).all()
    assert inst.meta["map"]["name"] == name.removesuffix(".map")  # type: ignore[index]


@pytest.mark.parametrize("name", shipped_maps())
def test_full_comm_episode_delivers_every_task(name: str) -> None:
    from bench.compose import simulate
    from sim.config import SimConfig

    inst = _small_cfg(name)
    res = simulate(inst, SimConfig(scheme="comm", mrta="greedy"), seed=0)
    assert not res.metrics["failed"]
    assert res.metrics["tasks_done"] == inst.n_tasks


def test_rule_groups_types_in_bands_and_keeps_stations_apart() -> None:
    inst = generate(config_for("paper", map="room-32-32-4.map", agents=4))
    types = inst.omega + 1
    for s in inst.stations:
        assert s.type * 32 // types <= s.cell[0] < (s.type + 1) * 32 // types
    cells = [s.cell for s in inst.stations]
    for i, a in enumerate(cells):
        for b in cells[i + 1 :]:
            assert max(abs(a[0] - b[0]), abs(a[1] - b[1])) >= MIN_GAP
    again = generate(config_for("paper", map="room-32-32-4.map", agents=4, seed=7))
    assert [s.cell for s in again.stations] == cells  # the rule does not depend on the seed


def test_removable_cells_brute_force() -> None:
    """A cell the rule accepts never disconnects the floor when it becomes a station."""
    rng = np.random.default_rng(3)
    for _ in range(30):
        free = rng.random((6, 7)) < 0.7
        ok = removable_cells(free)
        for y, x in np.argwhere(ok):
            cut = free.copy()
            cut[y, x] = False
            assert _components(cut) <= _components(free)
            assert any(
                0 <= y + dy < 6 and 0 <= x + dx < 7 and free[y + dy, x + dx]
                for dx, dy in ((0, 1), (0, -1), (1, 0), (-1, 0))
            )


def _components(free: np.ndarray) -> int:
    seen = np.zeros_like(free)
    n = 0
    for y, x in np.argwhere(free):
        if seen[y, x]:
            continue
        n += 1
        stack = [(y, x)]
        seen[y, x] = True
        while stack:
            cy, cx = stack.pop()
            for ny, nx in ((cy + 1, cx), (cy - 1, cx), (cy, cx + 1), (cy, cx - 1)):
                inside = 0 <= ny < free.shape[0] and 0 <= nx < free.shape[1]
                if inside and free[ny, nx] and not seen[ny, nx]:
                    seen[ny, nx] = True
                    stack.append((ny, nx))
    return n


def _write(tmp: Path, name: str, rows: list[str]) -> str:
    p = tmp / name
    p.write_text(f"type octile\nheight {len(rows)}\nwidth {len(rows[0])}\nmap\n" + "\n".join(rows))
    return str(p)


def test_unplaceable_layout_is_one_input_error(tmp_path: Path) -> None:
    tiny = _write(tmp_path, "tiny.map", ["......"] * 3)
    with pytest.raises(InputError, match="cannot place station") as info:
        generate(config_for("paper", map=tiny))
    assert info.value.field == "map"


def test_disconnected_map_is_one_input_error(tmp_path: Path) -> None:
    split = _write(tmp_path, "split.map", ["....@....", "....@...."] * 2)
    with pytest.raises(InputError, match="not connected"):
        generate(config_for("small", map=split))


def test_station_file(tmp_path: Path) -> None:
    grid = _write(tmp_path, "g.map", ["........"] * 6)
    spec = tmp_path / "st.txt"
    spec.write_text("# small layout\n0 1 1\n1 4 1\n2 6 4\nR 0 5\n")
    inst = generate(config_for("small", map=grid, stations_file=str(spec)))
    assert [(s.type, s.cell) for s in inst.stations] == [(0, (1, 1)), (1, (4, 1)), (2, (6, 4))]
    assert inst.resupply == ((0, 5),)
    assert inst.meta["map"]["stations"]["file"] == "st.txt"  # type: ignore[index]
    spec.write_text("0 1 1\n2 6 4\n")
    with pytest.raises(InputError, match=r"missing \[1\]"):
        generate(config_for("small", map=grid, stations_file=str(spec)))
    spec.write_text("0 1 1\n1 9 1\n2 6 4\n")
    with pytest.raises(InputError, match="not a passable cell"):
        generate(config_for("small", map=grid, stations_file=str(spec)))
    spec.write_text("0 0 0\n1 1 0\n2 0 1\n")  # (0,0) walled in by two stations
    with pytest.raises(InputError, match=r"unreachable|cannot reach"):
        generate(config_for("small", map=grid, stations_file=str(spec)))


def test_config_refuses_infinite_slack_and_rectangle_beyond_60() -> None:
    with pytest.raises(ValueError, match="finite"):
        config_for("paper", deadline_slack=float("inf"))
    with pytest.raises(ValueError, match="60"):
        config_for("paper", width=80)
    with pytest.raises(ValueError, match="stations_file"):
        config_for("paper", stations_file="x.txt")


def _set_files() -> list[str]:
    from instances import build_sets

    return [e.file for e in build_sets.map_entries()]


def test_maps_set_manifest_and_bytes() -> None:
    import json

    from instances import build_sets

    folder = build_sets.SETS_DIR / "maps"
    man = json.loads((folder / "manifest.json").read_text())
    assert [r["file"] for r in man["files"]] == _set_files()
    maps = {e.overrides["map"] for e in build_sets.map_entries()}
    assert maps == {m for m in shipped_maps() if m != "warehouse-20-40-10-2-2.map"}
    for e in build_sets.map_entries()[::4]:  # one file per map regenerates byte for byte
        assert build_sets.render(e) == (folder / e.file).read_text(encoding="utf-8")


def _episode_delivers_all(file: str) -> None:
    from bench.compose import simulate
    from instances import build_sets
    from instances.io import load_instance
    from sim.config import SimConfig

    inst = load_instance(build_sets.SETS_DIR / "maps" / file)
    res = simulate(inst, SimConfig(scheme="comm", mrta="greedy"), seed=0)
    assert res.metrics["tasks_done"] == inst.n_tasks and not res.metrics["failed"]


@pytest.mark.parametrize("file", _set_files()[::4])
def test_shipped_map_instance_full_comm_episode(file: str) -> None:
    _episode_delivers_all(file)


@pytest.mark.slow
@pytest.mark.parametrize("file", _set_files())
def test_every_shipped_map_instance_full_comm_episode(file: str) -> None:
    _episode_delivers_all(file)
