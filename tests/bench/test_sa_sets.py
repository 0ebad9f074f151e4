"""The SA-on-the-sets table: per-instance gaps to the best known, the set's summary."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from bench.experiments.table_sweeps import SETS, references
from bench.report.sa_sets import rows_markdown
from instances.errors import InputError
from tests.bench.conftest import md_rows


def test_rows_and_summary() -> None:
    refs = {"a": 40, "b": 100}
    done = [("a", 1, 42, 0.5), ("a", 0, 40, 0.25), ("b", 0, 99, 1.0), ("b", 1, 106, 2.0)]
    rows = rows_markdown("x", refs, done)
    cells = md_rows(rows[0])
    assert cells[0][2] == "SA, seeds 0-1"
    assert cells[1] == ["a", "40", "40 42", "2.5%", "5.0%", "0.50"]  # runs in seed order
    assert cells[2] == ["b", "100", "99 106", "2.5%", "6.0%", "2.00"]
    # gaps 0, 5, -1, 6: median 2.5, largest 6; 5.0 is within the bound, 6 above it
    assert rows[-1].startswith("**x**: 4 runs; median gap 2.50% (goal <= 1%), largest 6.0%")
    assert rows[-1].endswith("1 runs above 5%; 1 runs below the best known.")


def test_shipped_sets_have_references_and_unknown_set_is_an_input_error() -> None:
    small = references("small")
    manifest = json.loads((SETS / "small" / "manifest.json").read_text())
    assert set(small) == {Path(e["file"]).stem for e in manifest["files"]}
    assert all(v > 0 for v in small.values())
    with pytest.raises(InputError, match=r"no references\.json for set 'nope'"):
        references("nope")
