"""Trace files: npz and CSV round trips, CSV conventions, bad files -> one-line InputError."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from instances.errors import InputError
from sim.channel import ChannelConfig, generate_trace
from sim.trace import ArrayTrace
from sim.trace_io import load_trace, load_trace_with_meta, save_trace


@pytest.fixture
def trace() -> ArrayTrace:
    return generate_trace(ChannelConfig(4, 2, 2, 0.1), 5, 37, np.random.default_rng(7))


@pytest.mark.parametrize("suffix", [".npz", ".csv"])
def test_round_trip_identical(tmp_path: Path, trace: ArrayTrace, suffix: str) -> None:
    path = tmp_path / f"t{suffix}"
    save_trace(trace, path, channel=ChannelConfig(4, 2, 2, 0.1), seed=7)
    back = load_trace(path, n_agents=5)
    assert back.ok.dtype == np.bool_
    assert np.array_equal(back.ok, trace.ok)


@settings(max_examples=20, deadline=None)
@given(
    ok=st.integers(1, 6).flatmap(
        lambda a: st.lists(st.lists(st.booleans(), min_size=a, max_size=a), min_size=1, max_size=8)
    )
)
def test_round_trip_any_array(
    tmp_path_factory: pytest.TempPathFactory, ok: list[list[bool]]
) -> None:
    """Includes all-False traces and trailing lost slots (kept by the CSV's declarations)."""
    arr = np.array(ok, dtype=bool)
    d = tmp_path_factory.mktemp("rt")
    for suffix in (".npz", ".csv"):
        save_trace(ArrayTrace(arr), d / f"t{suffix}")
        assert np.array_equal(load_trace(d / f"t{suffix}").ok, arr)


def test_npz_metadata(tmp_path: Path, trace: ArrayTrace) -> None:
    cfg = ChannelConfig(4, 2, 2, 0.1)
    save_trace(trace, tmp_path / "t.npz", channel=cfg, seed=7)
    back, meta = load_trace_with_meta(tmp_path / "t.npz", past_end="lost")
    assert (meta.n_slots, meta.n_agents, meta.seed, meta.version) == (37, 5, 7, 1)
    assert meta.channel is not None and ChannelConfig(**meta.channel) == cfg
    assert back.past_end == "lost"


def test_csv_missing_rows_are_lost(tmp_path: Path) -> None:
    p = tmp_path / "log.csv"
    p.write_text("slot,agv,uplink_ok,rssi\n0,0,1,-40\n0,1,0,-41\n2,1,true,-50\n")
    tr = load_trace(p)
    assert tr.ok.tolist() == [[True, False], [False, False], [False, True]]


def test_csv_declarations_extend_the_trace(tmp_path: Path) -> None:
    p = tmp_path / "log.csv"
    p.write_text("# from a testbed\n# n_agents=3\n# n_slots=5\nslot,agv,uplink_ok\n1,0,1\n")
    tr = load_trace(p, n_agents=3)
    assert tr.ok.shape == (5, 3)
    assert tr.ok.sum() == 1 and tr.ok[1, 0]


def test_past_end_rules(tmp_path: Path, trace: ArrayTrace) -> None:
    path = tmp_path / "t.npz"
    save_trace(trace, path)
    assert np.array_equal(load_trace(path).uplink(37), trace.ok[0])
    assert not load_trace(path, past_end="lost").uplink(40).any()
    with pytest.raises(IndexError):
        load_trace(path, past_end="error").uplink(37)
    with pytest.raises(InputError, match="37 slots, 100 needed"):
        load_trace(path, past_end="error", min_slots=100)
    load_trace(path, past_end="wrap", min_slots=100)  # the rule covers the rest


def test_agent_count_must_match(tmp_path: Path, trace: ArrayTrace) -> None:
    for suffix in (".npz", ".csv"):
        save_trace(trace, tmp_path / f"t{suffix}")
        with pytest.raises(InputError, match="5 AGVs, the instance has 6"):
            load_trace(tmp_path / f"t{suffix}", n_agents=6)


BAD_CSV = {
    "missing_column": ("slot,agv\n0,0\n", "lacks column"),
    "non_integer_slot": ("slot,agv,uplink_ok\n0.5,0,1\n", "slot='0.5'"),
    "negative_agv": ("slot,agv,uplink_ok\n0,-1,1\n", "agv='-1'"),
    "bad_bool": ("slot,agv,uplink_ok\n0,0,maybe\n", "uplink_ok='maybe'"),
    "empty_cell": ("slot,agv,uplink_ok\n0,,1\n", "agv"),
    "duplicate": ("slot,agv,uplink_ok\n0,0,1\n0,0,0\n", "duplicate row for slot 0, agv 0"),
    "agv_out_of_range": ("# n_agents=2\nslot,agv,uplink_ok\n0,2,1\n", "agv 2 out of range"),
    "header_only": ("slot,agv,uplink_ok\n", "no rows"),
    "empty": ("", "empty"),
    "ragged": ("slot,agv,uplink_ok\n0,0,1,5,6\n", "bad CSV"),
}


@pytest.mark.parametrize("name", sorted(BAD_CSV))
def test_bad_csv(tmp_path: Path, name: str) -> None:
    text, needle = BAD_CSV[name]
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(InputError) as e:
        load_trace(p)
    line = e.value.one_line()
    assert needle in line and "\n" not in line
    assert str(p) in line


def test_csv_agv_out_of_instance_range(tmp_path: Path) -> None:
    p = tmp_path / "t.csv"
    p.write_text("slot,agv,uplink_ok\n0,7,1\n")
    with pytest.raises(InputError, match="8 AGVs, the instance has 4"):
        load_trace(p, n_agents=4)


def _bad_npz(tmp_path: Path, name: str) -> Path:
    p = tmp_path / "bad.npz"
    if name == "garbage":
        p.write_bytes(b"not a zip at all")
    elif name == "no_ok":
        np.savez_compressed(p, other=np.zeros(3))
    elif name == "not_bool":
        np.savez_compressed(p, ok=np.zeros((3, 2), dtype=np.int8))
    elif name == "one_d":
        np.savez_compressed(p, ok=np.zeros(3, dtype=bool))
    elif name == "meta_mismatch":
        meta = {"format": "agvbench-trace", "version": 1, "n_agents": 9, "n_slots": 3}
        np.savez_compressed(p, ok=np.zeros((3, 2), dtype=bool), meta=np.array(json.dumps(meta)))
    elif name == "future_version":
        meta = {"format": "agvbench-trace", "version": 99, "n_agents": 2, "n_slots": 3}
        np.savez_compressed(p, ok=np.zeros((3, 2), dtype=bool), meta=np.array(json.dumps(meta)))
    elif name == "bad_channel":
        meta = {"format": "agvbench-trace", "version": 1, "n_agents": 2, "n_slots": 3,
                "channel": {"channels": 2, "select": 5}}  # fmt: skip
        np.savez_compressed(p, ok=np.zeros((3, 2), dtype=bool), meta=np.array(json.dumps(meta)))
    elif name == "pickled":
        np.savez_compressed(p, ok=np.array([{"a": 1}], dtype=object))
    return p


@pytest.mark.parametrize(
    ("name", "needle"),
    [
        ("garbage", "not a readable npz"),
        ("no_ok", "lacks the array 'ok'"),
        ("not_bool", "2-D bool"),
        ("one_d", "2-D bool"),
        ("meta_mismatch", "meta says 3 slots x 9 AGVs"),
        ("future_version", "version 99"),
        ("pickled", "not a readable npz"),
        ("bad_channel", "channel is invalid"),
    ],
)
def test_bad_npz(tmp_path: Path, name: str, needle: str) -> None:
    with pytest.raises(InputError) as e:
        load_trace(_bad_npz(tmp_path, name))
    assert needle in e.value.one_line()


def test_not_a_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="no such file"):
        load_trace(tmp_path / "missing.npz")
    (tmp_path / "dir.npz").mkdir()
    with pytest.raises(InputError, match="not a file"):
        load_trace(tmp_path / "dir.npz")


def test_unknown_suffix(tmp_path: Path, trace: ArrayTrace) -> None:
    p = tmp_path / "t.txt"
    p.write_text("slot,agv,uplink_ok\n")
    with pytest.raises(InputError, match=r"\.npz or \.csv"):
        load_trace(p)
    with pytest.raises(InputError, match=r"\.npz or \.csv"):
        save_trace(trace, tmp_path / "t.json")


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("# n_slots=999999999999\nslot,agv,uplink_ok\n0,0,1\n", "exceeds the limit of 100,000,000"),
        ("# n_agents=2000000\n# n_slots=100\nslot,agv,uplink_ok\n0,0,1\n", "exceeds the limit"),
        ("slot,agv,uplink_ok\n99999999999,0,1\n", "exceeds the limit"),
        ("slot,agv,uplink_ok\n99999999999999999999,0,1\n", r"in \[0, 10\^18\)"),
    ],
)
def test_oversized_csv_is_refused_before_allocating(tmp_path: Path, text: str, needle: str) -> None:
    p = tmp_path / "big.csv"
    p.write_text(text)
    with pytest.raises(InputError, match=needle):
        load_trace(p)


def test_oversized_npz_is_refused_from_its_header(tmp_path: Path) -> None:
    import zipfile

    p = tmp_path / "big.npz"
    with zipfile.ZipFile(p, "w") as z, z.open("ok.npy", "w") as f:  # header only: 60 GB declared
        header = {"descr": "|b1", "fortran_order": False, "shape": (10**9, 60)}
        np.lib.format.write_array_header_1_0(f, header)
    with pytest.raises(InputError, match=r"shape \(1000000000, 60\) exceeds the limit"):
        load_trace(p)
