"""``agvbench simulate`` end to end (JSON, events, GIF, one-line errors) and the animation."""

from __future__ import annotations

import json
from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from PIL import Image

from bench.cli import main

SMALL = "gen:paper,agents=6,lines=6,batches=2,seed=1"


def _run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = main(["simulate", *args])
    out, err = capsys.readouterr()
    return code, out, err


def test_json_events_and_gif(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    ev, gif = tmp_path / "ev.jsonl", tmp_path / "floor.gif"
    code, out, _ = _run(
        capsys,
        SMALL,
        "--scheme",
        "comm",
        "--mrta",
        "greedy",
        "--channel",
        "model=independent,sigma=0.2",
        "--json",
        "--events",
        str(ev),
        "--animate",
        str(gif),
    )
    assert code == 0
    m = json.loads(out)
    assert m["tasks_done"] == m["n_tasks"] == 24 and m["scheme"] == "comm"
    lines = [json.loads(x) for x in ev.read_text().splitlines()]
    assert sum(e["event"] == "deliver" for e in lines) == 24 and lines[-1]["event"] == "end"
    with Image.open(gif) as im:
        assert im.n_frames == m["makespan"] + 1


def test_table_output_and_physics_flags(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(
        capsys,
        SMALL,
        "--scheme",
        "local",
        "--mrta",
        "greedy",
        "--collision-delay",
        "5",
        "--safety-stay",
        "1",
        "--kappa-star",
        "4",
    )
    assert code == 0 and "makespan" in out


@pytest.mark.parametrize(
    "args",
    [
        ["--scheme", "local", "--channel", "model=independent,sigma=0.1"],
        ["--scheme", "warp"],
        ["--kappa-star", "1"],
        ["--channel", "C=0"],
        ["--seed", "-1"],
        ["--plan", "/nonexistent/plan.json"],
    ],
)
def test_bad_input_is_one_line(capsys: pytest.CaptureFixture[str], args: list[str]) -> None:
    code, _, err = _run(capsys, SMALL, "--mrta", "greedy", *args)
    assert code == 2
    assert err.startswith("error:") and len(err.strip().splitlines()) == 1


def test_missing_instance_file(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = _run(capsys, "/nonexistent/instance.json")
    assert code == 2 and err.startswith("error:")


@given(slots=st.integers(1, 2000), every=st.integers(1, 50))
def test_frames_end_on_the_last_slot(slots: int, every: int) -> None:
    from sim.animate import frame_slots

    ts = frame_slots(slots, every)
    assert ts[0] == 0 and ts[-1] == slots - 1
    assert all(0 < b - a <= every for a, b in pairwise(ts))


def test_gif_last_frame_and_legend(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from sim.animate import CELL, LEGEND, TOP, legend_lines

    gif = tmp_path / "floor.gif"
    code, out, err = _run(capsys, SMALL, "--mrta", "greedy", "--json", "--animate", str(gif),
                          "--animate-every", "7")  # fmt: skip
    assert code == 0 and f"wrote {gif}" in err
    m = json.loads(out)
    with Image.open(gif) as im:
        assert im.n_frames == -(-(m["makespan"] + 1) // 7) + (m["makespan"] % 7 != 0)
        w, h = im.size
        im.seek(im.n_frames - 1)
        last = np.asarray(im.convert("RGB"))
    floor_h = h - TOP - (14 * len(legend_lines(w)) + 6)
    assert floor_h % CELL == 0  # the band below the floor is the legend
    band = last[TOP + floor_h :].astype(int)
    assert LEGEND[1][2] == "AGV, carrying"
    r, g, b = band[..., 0], band[..., 1], band[..., 2]
    assert ((b > r + 60) & (b > g + 60)).any()  # its blue swatch (palette-quantised)
    assert (band.sum(axis=2) < 200).sum() > 200  # and dark label text
