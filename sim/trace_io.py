"""Reception trace files: compressed numpy (``.npz``) and plain CSV (``.csv``).

``.npz`` (written by :func:`save_trace`): array ``ok`` (bool, shape (slots, agents)) and
array ``meta`` holding one JSON string ``{"format": "agvbench-trace", "version": 1,
"n_agents", "n_slots", "seed", "channel"}`` (``seed``/``channel`` may be null).

``.csv`` (for traces made elsewhere: a network simulator, a testbed packet log): a header
row with at least the columns ``slot,agv,uplink_ok`` (extra columns are ignored); slot and
agv are integers from 0, uplink_ok is 0/1 or true/false. **A missing (slot, agv) row means
the uplink was lost.** The trace has max(slot)+1 slots and max(agv)+1 AGVs unless
leading comment lines declare them (``# n_agents=K``, ``# n_slots=N``): declare them when
the last slots or AGVs have no rows. :func:`save_trace` writes every row and both comments,
so a round trip is exact.

A trace is held as a dense (slots x agents) bool array, so its size is capped at
``MAX_TRACE_CELLS`` (10^8 cells, 100 MB): a larger declared or stored size is refused before
anything is allocated.

Past its last slot a trace follows ``past_end`` (see :class:`sim.trace.ArrayTrace`):
``wrap`` (default) replays from slot 0, ``lost`` loses every uplink, ``error`` raises.
"""

from __future__ import annotations

import io
import json
import re
import warnings
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from instances.errors import InputError
from instances.writers import atomic_path
from sim.channel import ChannelConfig
from sim.channel_config import PAST_END_RULES
from sim.trace import ArrayTrace, PastEnd

FORMAT = "agvbench-trace"
VERSION = 1
CSV_COLUMNS = ("slot", "agv", "uplink_ok")

_TRUE = {"1", "true", "t", "yes"}
_FALSE = {"0", "false", "f", "no"}
MAX_TRACE_CELLS = 100_000_000
_DECL = re.compile(r"#.*?\b(n_agents|n_slots)\s*=\s*([0-9]+)")


@dataclass(frozen=True)
class TraceMeta:
    """Where a trace came from (``seed``/``channel`` are None for traces made elsewhere)."""

    n_agents: int
    n_slots: int
    seed: int | None = None
    channel: dict[str, Any] | None = None
    version: int = VERSION


def save_trace(
    trace: ArrayTrace,
    path: str | Path,
    *,
    channel: ChannelConfig | None = None,
    seed: int | None = None,
) -> None:
    """Write ``trace`` as ``.npz`` (compressed, with metadata) or ``.csv`` (every row)."""
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix == ".npz":
        meta = TraceMeta(
            trace.n_agents, trace.n_slots, seed, channel.to_dict() if channel else None
        )
        with atomic_path(p) as tmp, tmp.open("wb") as fh:
            np.savez_compressed(fh, ok=trace.ok, meta=np.array(json.dumps(_meta_dict(meta))))
    elif suffix == ".csv":
        _write_csv(trace, p)
    else:
        raise InputError(f"trace file must end in .npz or .csv, got {p.name!r}", source=str(p))


def _meta_dict(meta: TraceMeta) -> dict[str, Any]:
    return {
        "format": FORMAT,
        "version": meta.version,
        "n_agents": meta.n_agents,
        "n_slots": meta.n_slots,
        "seed": meta.seed,
        "channel": meta.channel,
    }


def _write_csv(trace: ArrayTrace, p: Path) -> None:
    slots, agents = trace.ok.shape
    table = pd.DataFrame(
        {
            "slot": np.repeat(np.arange(slots), agents),
            "agv": np.tile(np.arange(agents), slots),
            "uplink_ok": trace.ok.reshape(-1).astype(np.int8),
        }
    )
    with atomic_path(p) as tmp, tmp.open("w", newline="") as fh:
        fh.write(f"# {FORMAT} v{VERSION}\n# n_agents={agents}\n# n_slots={slots}\n")
        table.to_csv(fh, index=False, lineterminator="\n")


def load_trace(
    path: str | Path,
    n_agents: int | None = None,
    past_end: PastEnd = "wrap",
    min_slots: int | None = None,
) -> ArrayTrace:
    """Read a ``.npz`` or ``.csv`` trace and check it fits the instance.

    ``n_agents``: the instance's fleet size; the trace must have exactly that many AGVs.
    ``min_slots``: slots the caller will read; a shorter trace is an error only under
    ``past_end="error"`` (otherwise the past-end rule covers the rest). Every problem is
    an :class:`InputError` with a one-line message naming the file.
    """
    return load_trace_with_meta(path, n_agents, past_end, min_slots)[0]


def load_trace_with_meta(
    path: str | Path,
    n_agents: int | None = None,
    past_end: PastEnd = "wrap",
    min_slots: int | None = None,
) -> tuple[ArrayTrace, TraceMeta]:
    """:func:`load_trace` plus the file's metadata."""
    p = Path(path)
    src = str(p)
    if past_end not in PAST_END_RULES:
        raise InputError(f"past_end must be one of {', '.join(PAST_END_RULES)}", field="past_end")
    if not p.is_file():
        raise InputError("not a file" if p.exists() else "no such file", source=src)
    suffix = p.suffix.lower()
    if suffix == ".npz":
        ok, meta = _read_npz(p)
    elif suffix == ".csv":
        ok, meta = _read_csv(p)
    else:
        raise InputError("trace file must end in .npz or .csv", source=src)
    if n_agents is not None and ok.shape[1] != n_agents:
        raise InputError(f"trace has {ok.shape[1]} AGVs, the instance has {n_agents}", source=src)
    if min_slots is not None and past_end == "error" and ok.shape[0] < min_slots:
        raise InputError(
            f"trace has {ok.shape[0]} slots, {min_slots} needed (past_end=error)", source=src
        )
    return ArrayTrace(ok, past_end=past_end), meta


def _read_npz(p: Path) -> tuple[np.ndarray, TraceMeta]:
    src = str(p)
    try:
        _check_npz_size(p)
        with np.load(p, allow_pickle=False) as data:
            if "ok" not in data.files:
                raise InputError("npz trace lacks the array 'ok'", source=src)
            ok = np.asarray(data["ok"])
            raw_meta = str(data["meta"][()]) if "meta" in data.files else None
    except InputError:
        raise
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as e:
        raise InputError(f"not a readable npz file ({type(e).__name__})", source=src) from None
    if ok.ndim != 2 or ok.dtype != np.bool_:
        raise InputError(
            f"array 'ok' must be 2-D bool (slots, agents), got {ok.dtype} {ok.shape}",
            source=src,
        )
    if ok.shape[0] == 0 or ok.shape[1] == 0:
        raise InputError(f"trace is empty: shape {ok.shape}", source=src)
    meta = _parse_meta(raw_meta, ok, src)
    return ok, meta


def check_trace_size(
    n_slots: int, n_agents: int, src: str | None = None, field: str | None = None
) -> None:
    """Refuse a trace of more than ``MAX_TRACE_CELLS`` slot-AGV cells (read, written or
    simulated: one bool per cell)."""
    if n_slots * n_agents > MAX_TRACE_CELLS:
        raise InputError(
            f"a trace of {n_slots} slots x {n_agents} AGVs exceeds the limit of "
            f"{MAX_TRACE_CELLS:,} slot-AGV cells",
            source=src,
            field=field,
        )


def _check_npz_size(p: Path) -> None:
    """Refuse an oversized 'ok' array from its .npy header, before numpy allocates it."""
    with zipfile.ZipFile(p) as z:
        if "ok.npy" not in z.namelist():
            return  # np.load reports the missing array
        with z.open("ok.npy") as f:
            version = np.lib.format.read_magic(f)
            read = (
                np.lib.format.read_array_header_1_0
                if version == (1, 0)
                else np.lib.format.read_array_header_2_0
            )
            shape = read(f)[0]
    if int(np.prod(shape, dtype=object)) > MAX_TRACE_CELLS:
        raise InputError(
            f"array 'ok' of shape {shape} exceeds the limit of {MAX_TRACE_CELLS:,} cells",
            source=str(p),
        )


def _parse_meta(raw: str | None, ok: np.ndarray, src: str) -> TraceMeta:
    if raw is None:
        return TraceMeta(int(ok.shape[1]), int(ok.shape[0]))
    try:
        d = json.loads(raw)
    except json.JSONDecodeError:
        raise InputError("npz 'meta' is not JSON", source=src) from None
    if not isinstance(d, dict) or d.get("format") != FORMAT:
        raise InputError(f"npz 'meta' is not an {FORMAT} header", source=src)
    version = d.get("version")
    if not isinstance(version, int) or version > VERSION:
        raise InputError(f"unsupported trace format version {version!r}", source=src)
    rows, cols = int(ok.shape[0]), int(ok.shape[1])
    if d.get("n_slots") != rows or d.get("n_agents") != cols:
        raise InputError(
            f"meta says {d.get('n_slots')} slots x {d.get('n_agents')} AGVs, "
            f"array is {rows} x {cols}",
            source=src,
        )
    seed, channel = d.get("seed"), d.get("channel")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int)):
        raise InputError(f"npz 'meta' seed must be an integer or null, got {seed!r}", source=src)
    if channel is not None:
        try:
            ChannelConfig(**channel)
        except (TypeError, InputError) as e:
            raise InputError(f"npz 'meta' channel is invalid: {e}", source=src) from None
    return TraceMeta(cols, rows, seed, channel, version)


def _read_csv(p: Path) -> tuple[np.ndarray, TraceMeta]:
    src = str(p)
    try:
        text = p.read_text()
    except UnicodeDecodeError:
        raise InputError("not a text CSV file", source=src) from None
    declared = _declarations(text)
    try:
        with warnings.catch_warnings():
            # Rows longer than the header: pandas would silently shift or drop fields.
            warnings.simplefilter("error", pd.errors.ParserWarning)
            df = pd.read_csv(
                io.StringIO(text), comment="#", dtype=str, skipinitialspace=True, index_col=False
            )
    except pd.errors.ParserWarning:
        raise InputError("bad CSV: a row has more fields than the header", source=src) from None
    except pd.errors.EmptyDataError:
        raise InputError("CSV trace is empty", source=src) from None
    except pd.errors.ParserError as e:
        raise InputError(f"bad CSV: {str(e).splitlines()[0]}", source=src) from None
    df.columns = [str(c).strip().lower() for c in df.columns]
    missing = [c for c in CSV_COLUMNS if c not in df.columns]
    if missing:
        raise InputError(f"CSV lacks column(s) {', '.join(missing)}", source=src)
    if df.empty:
        raise InputError("CSV trace has no rows", source=src)
    slot = _int_column(df, "slot", src)
    agv = _int_column(df, "agv", src)
    okv = _bool_column(df, src)
    return _assemble(slot, agv, okv, declared, src)


def _declarations(text: str) -> dict[str, int]:
    found: dict[str, int] = {}
    for line in text.splitlines():
        if not line.startswith("#"):
            break
        for m in _DECL.finditer(line):
            found[m.group(1)] = int(m.group(2))
    return found


def _int_column(df: pd.DataFrame, name: str, src: str) -> np.ndarray:
    col = df[name].str.strip()
    # at most 18 digits: fits in int64 (larger values are out of range anyway)
    bad = ~col.str.fullmatch(r"[0-9]{1,18}").fillna(False).astype(bool)
    if bad.any():
        row = int(np.flatnonzero(bad.to_numpy())[0])
        raise InputError(
            f"row {row + 1}: {name}={df[name].iloc[row]!r} is not an integer in [0, 10^18)",
            source=src,
        )
    return col.astype(np.int64).to_numpy()


def _bool_column(df: pd.DataFrame, src: str) -> np.ndarray:
    col = df["uplink_ok"].fillna("").str.strip().str.lower()
    is_true, is_false = col.isin(_TRUE), col.isin(_FALSE)
    bad = ~(is_true | is_false)
    if bad.any():
        row = int(np.flatnonzero(bad.to_numpy())[0])
        raise InputError(
            f"row {row + 1}: uplink_ok={df['uplink_ok'].iloc[row]!r} is not 0/1/true/false",
            source=src,
        )
    return is_true.to_numpy()


def _assemble(
    slot: np.ndarray, agv: np.ndarray, okv: np.ndarray, declared: dict[str, int], src: str
) -> tuple[np.ndarray, TraceMeta]:
    n_slots = declared.get("n_slots", int(slot.max()) + 1)
    n_agents = declared.get("n_agents", int(agv.max()) + 1)
    if n_slots < 1 or n_agents < 1:
        raise InputError("declared n_slots and n_agents must be >= 1", source=src)
    check_trace_size(n_slots, n_agents, src)
    if agv.max() >= n_agents:
        raise InputError(f"agv {int(agv.max())} out of range (n_agents={n_agents})", source=src)
    if slot.max() >= n_slots:
        raise InputError(f"slot {int(slot.max())} out of range (n_slots={n_slots})", source=src)
    flat = slot * n_agents + agv
    uniq, counts = np.unique(flat, return_counts=True)
    if (counts > 1).any():
        dup = int(uniq[np.argmax(counts > 1)])
        raise InputError(
            f"duplicate row for slot {dup // n_agents}, agv {dup % n_agents}", source=src
        )
    ok = np.zeros(n_slots * n_agents, dtype=bool)
    ok[flat[okv]] = True
    return ok.reshape(n_slots, n_agents), TraceMeta(n_agents, n_slots)
