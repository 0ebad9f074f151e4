"""``agvbench simulate`` end to end (JSON, events, GIF, one-line errors) and the animation."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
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
        "--sigma",
        "0.2",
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
        ["--scheme", "local", "--sigma", "0.1"],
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
