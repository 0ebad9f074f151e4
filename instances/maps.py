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

import numpy as np

from instances.errors import InputError
from instances.floorbfs import UNREACHABLE, bfs, neighbour_table
from instances.limits import MAX_MAP_BYTES, check_input_file, is_ascii_int
from instances.schema import MAX_SIDE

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
    if raw is None or not is_ascii_int(raw) or not 2 <= int(raw) <= MAX_SIDE:
        raise InputError(
            f"{name}: header needs '{key} N' with 2 <= N <= {MAX_SIDE}, got {raw!r}", field="map"
        )
    return int(raw)


def load_map(path: str | Path) -> GridMap:
    """Read and parse a ``.map`` file; its name is the file name without ``.map``."""
    p = Path(path)
    check_input_file(p, MAX_MAP_BYTES, field="map")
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


def resolve_map(ref: str | Path) -> GridMap:
    """A map by path, or by the file name of a shipped map when no such path exists."""
    p = Path(ref)
    if p.is_file() or p.parent != Path("."):
        return load_map(p)
    if str(ref) in shipped_maps():
        return shipped_map(str(ref))
    return load_map(p)


def free_mask(gm: GridMap) -> np.ndarray:
    """``(height, width)`` bool array, True on passable cells."""
    mask = np.ones((gm.height, gm.width), dtype=bool)
    for x, y in gm.blocked:
        mask[y, x] = False
    return mask


def check_connected(gm: GridMap) -> None:
    """Every passable cell must reach every other (4-connected), else one :class:`InputError`."""
    free = free_mask(gm)
    ys, xs = np.nonzero(free)
    if len(xs) == 0:
        raise InputError(f"{gm.name}: the map has no passable cell", field="map")
    first = int(ys[0]) * gm.width + int(xs[0])
    seen = (bfs(*neighbour_table(free), [first]) < UNREACHABLE).reshape(free.shape)
    cut = np.argwhere(free & ~seen)
    if len(cut):
        y, x = (int(v) for v in cut[0])
        raise InputError(
            f"{gm.name}: passable cells are not connected: ({x}, {y}) cannot reach "
            f"({int(xs[0])}, {int(ys[0])})",
            field="map",
        )


# ---------------------------------------------------------------- the station placement rule
# The 8 cells around a cell, clockwise from north; even positions are the 4-neighbours.
RING = ((0, -1), (1, -1), (1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1))
MIN_GAP = 3  # Chebyshev distance between stations: their 3x3 neighbourhoods never overlap


def _removable(code: int) -> bool:
    """Whether a free cell whose ring of 8 neighbours is free as in ``code`` (bit i = RING[i])
    can become a station: it keeps a free 4-neighbour (its access cell) and all its free
    4-neighbours join up around it (one run of consecutive free ring cells holds them all),
    so any path through the cell can step around it and the floor stays connected."""
    bits = [(code >> i) & 1 for i in range(8)]
    if not any(bits[i] for i in (0, 2, 4, 6)):
        return False
    if all(bits):
        return True
    start = bits.index(0)
    runs_with_access = 0
    in_run = has_access = False
    for j in range(1, 9):
        i = (start + j) % 8
        if bits[i]:
            has_access |= i % 2 == 0
            in_run = True
        elif in_run:
            runs_with_access += has_access
            in_run = has_access = False
    return runs_with_access == 1


_REMOVABLE = np.array([_removable(c) for c in range(256)], dtype=bool)


def removable_cells(free: np.ndarray) -> np.ndarray:
    """``(H, W)`` bool: free cells a station may take without disconnecting the floor."""
    h, w = free.shape
    pad = np.zeros((h + 2, w + 2), dtype=np.int64)
    pad[1:-1, 1:-1] = free
    code = np.zeros((h, w), dtype=np.int64)
    for i, (dx, dy) in enumerate(RING):
        code |= pad[1 + dy : 1 + dy + h, 1 + dx : 1 + dx + w] << i
    return free & _REMOVABLE[code]


def place_stations(gm: GridMap, types: int, per_type: int) -> list[tuple[Cell, int]]:
    """The documented placement rule (``docs/maps.md``): ``(cell, type)``.

    The map is cut into ``types`` vertical bands of equal width, type t in band t (the
    paper's columns by type, left to right). Station i of type t goes to the allowed cell
    of band t nearest (Manhattan) to the band's centre column at row
    ``(2i + 1) * H // (2 * per_type)``, ties by row then column. Allowed: a passable cell
    that :func:`removable_cells` accepts and at Chebyshev distance >= 3 from every station
    already placed (so stations never share an access cell or cut off each other's)."""
    ok = removable_cells(free_mask(gm))
    ys, xs = (a.astype(np.int64) for a in np.nonzero(ok))
    taken = np.zeros(len(xs), dtype=bool)
    out: list[tuple[Cell, int]] = []
    for t in range(types):
        lo, hi = t * gm.width // types, (t + 1) * gm.width // types
        tx = (lo + hi - 1) // 2
        band = (xs >= lo) & (xs < hi)
        for i in range(per_type):
            ty = (2 * i + 1) * gm.height // (2 * per_type)
            cand = np.flatnonzero(band & ~taken)
            if len(cand) == 0:
                raise InputError(
                    f"{gm.name}: cannot place station {i + 1} of {per_type} of type {t} in "
                    f"columns {lo}..{hi - 1} (needs a passable cell whose removal keeps the "
                    f"floor connected, {MIN_GAP}+ cells from other stations)",
                    field="map",
                )
            d = np.abs(xs[cand] - tx) + np.abs(ys[cand] - ty)
            j = cand[np.lexsort((xs[cand], ys[cand], d))[0]]
            cx, cy = int(xs[j]), int(ys[j])
            out.append(((cx, cy), t))
            taken |= (np.abs(xs - cx) < MIN_GAP) & (np.abs(ys - cy) < MIN_GAP)
    return out


def place_resupply(gm: GridMap, count: int, stations: set[Cell]) -> list[Cell]:
    """Resupply point r goes to the free non-station cell nearest (Manhattan) to
    ``(0, y_r)``, the y_r evenly spaced down the west edge as in the paper preset (its
    column 0); ties by row then column."""
    free = free_mask(gm)
    for x, y in stations:
        free[y, x] = False
    ys, xs = (a.astype(np.int64) for a in np.nonzero(free))
    used = np.zeros(len(xs), dtype=bool)
    targets: list[float] = np.linspace(0, gm.height - 1, count + 2)[1:-1].tolist()
    out: list[Cell] = []
    for ty in targets:
        cand = np.flatnonzero(~used)
        if len(cand) == 0:
            raise InputError(f"{gm.name}: no free cell left for a resupply point", field="map")
        d = xs[cand] + np.abs(ys[cand] - round(float(ty)))
        j = cand[np.lexsort((xs[cand], ys[cand], d))[0]]
        used[j] = True
        out.append((int(xs[j]), int(ys[j])))
    return out


# ---------------------------------------------------------------- station layout files
def read_station_file(path: str | Path, gm: GridMap) -> tuple[list[tuple[Cell, int]], list[Cell]]:
    """A station layout: one ``TYPE X Y`` line per station, ``R X Y`` per resupply point,
    ``#`` comments. Cells must be passable on ``gm`` and distinct."""
    p = Path(path)
    check_input_file(p, MAX_MAP_BYTES, field="stations")
    try:
        text = p.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read station layout {p}: {exc}", field="stations") from None
    stations: list[tuple[Cell, int]] = []
    resupply: list[Cell] = []
    seen: set[Cell] = set()
    for n, line in enumerate(text.splitlines(), start=1):
        parts = line.split("#", 1)[0].split()
        if not parts:
            continue
        where = f"{p.name} line {n}"
        if len(parts) != 3 or not all(is_ascii_int(v) for v in parts[1:]):
            raise InputError(f"{where}: expected 'TYPE X Y' or 'R X Y'", field="stations")
        if not (parts[0] == "R" or is_ascii_int(parts[0])):
            raise InputError(f"{where}: type must be an integer or R", field="stations")
        cell = (int(parts[1]), int(parts[2]))
        if not (cell[0] < gm.width and cell[1] < gm.height) or cell in gm.blocked:
            raise InputError(f"{where}: {cell} is not a passable cell of {gm.name}", "stations")
        if cell in seen:
            raise InputError(f"{where}: {cell} is listed twice", field="stations")
        seen.add(cell)
        if parts[0] == "R":
            resupply.append(cell)
        else:
            stations.append((cell, int(parts[0])))
    return stations, resupply
