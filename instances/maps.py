"""MovingAI ``.map`` grid maps (format in ``instances/maps/README.md``) as factory floors.

A map is parsed into its size, its blocked cells and its sha256, in the instance's own
convention: cell ``(x, y)`` is character ``x`` of map row ``y`` (row 0 is north). Passable:
``. G S``; blocked: ``@ O T W``; anything else is an error naming the row and column.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from instances.errors import InputError

Cell = tuple[int, int]
PASSABLE = frozenset(".GS")
BLOCKED = frozenset("@OTW")
SHIPPED_DIR = "maps"


@dataclass(frozen=True)
class GridMap:
    """A parsed map: ``blocked`` holds every non-passable cell."""

    name: str
    width: int
    height: int
    blocked: frozenset[Cell]
    sha256: str

    @property
    def passable(self) -> list[Cell]:
        """Passable cells in row-major order (north row first)."""
        b = self.blocked
        return [(x, y) for y in range(self.height) for x in range(self.width) if (x, y) not in b]


def parse_map(text: str, name: str = "map") -> GridMap:
    """Parse the text of a ``.map`` file; :class:`InputError` (field ``map``) on bad input."""
    lines = text.splitlines()
    header: dict[str, str] = {}
    i = 0
    while i < len(lines) and lines[i].strip() != "map":
        parts = lines[i].split()
        if len(parts) == 2:
            header[parts[0].lower()] = parts[1]
        elif parts:
            raise InputError(f"{name}: bad header line {i + 1}: {lines[i]!r}", field="map")
        i += 1
    if i == len(lines):
        raise InputError(f"{name}: no 'map' line before the grid", field="map")
    width, height = _size(header, "width", name), _size(header, "height", name)
    rows = lines[i + 1 : i + 1 + height]
    if len(rows) != height:
        raise InputError(f"{name}: {height} rows announced, {len(rows)} found", field="map")
    blocked: set[Cell] = set()
    for y, row in enumerate(rows):
        row = row.rstrip("\r")
        if len(row) != width:
            raise InputError(f"{name}: row {y} has {len(row)} cells, not {width}", field="map")
        for x, ch in enumerate(row):
            if ch in BLOCKED:
                blocked.add((x, y))
            elif ch not in PASSABLE:
                raise InputError(f"{name}: unknown cell {ch!r} at row {y}, col {x}", field="map")
    digest = hashlib.sha256(text.encode()).hexdigest()
    return GridMap(name, width, height, frozenset(blocked), digest)


def _size(header: dict[str, str], key: str, name: str) -> int:
    raw = header.get(key)
    if raw is None or not raw.isdigit() or int(raw) < 2:
        raise InputError(f"{name}: header needs '{key} N' with N >= 2, got {raw!r}", field="map")
    return int(raw)


def load_map(path: str | Path) -> GridMap:
    """Read and parse a ``.map`` file; its name is the file name without ``.map``."""
    p = Path(path)
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise InputError(f"cannot read map {p}: {exc.strerror}", field="map") from None
    return _from_bytes(raw, p.name)


def shipped_map(file_name: str) -> GridMap:
    """One of the maps shipped in ``instances/maps/`` (e.g. ``"room-32-32-4.map"``)."""
    res = resources.files("instances").joinpath(SHIPPED_DIR, file_name)
    if not res.is_file():
        raise InputError(f"no shipped map {file_name!r}", field="map")
    return _from_bytes(res.read_bytes(), file_name)


def shipped_maps() -> list[str]:
    """File names of the shipped ``.map`` files, sorted."""
    folder = resources.files("instances").joinpath(SHIPPED_DIR)
    return sorted(f.name for f in folder.iterdir() if f.name.endswith(".map"))


def _from_bytes(raw: bytes, file_name: str) -> GridMap:
    name = file_name.removesuffix(".map")
    try:
        text = raw.decode("ascii")
    except UnicodeDecodeError:
        raise InputError(f"{file_name}: not an ASCII .map file", field="map") from None
    gm = parse_map(text, name)
    # the hash is of the file's bytes, so it matches `sha256sum FILE`
    return GridMap(gm.name, gm.width, gm.height, gm.blocked, hashlib.sha256(raw).hexdigest())
