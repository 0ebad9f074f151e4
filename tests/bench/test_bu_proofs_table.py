"""The literature table's command reads the shipped reference file in its current format."""

from __future__ import annotations

from bench.references import load_references
from benchmarks.bu_proofs import originals, table
from instances.build_sets import SETS_DIR


def test_table_from_the_shipped_references() -> None:
    refs = load_references(SETS_DIR / "bu")
    text = table(str(SETS_DIR / "bu" / "references.json"), None)
    rows = {line.split(" | ")[0].lstrip("| "): line for line in text.splitlines()[2:]}
    assert set(rows) == set(originals())
    for name, line in rows.items():
        e = refs[name]
        ours = line.split(" | ")[1]
        if e["status"] == "optimal":
            assert ours.startswith(f"**{e['best_makespan']}** in "), line
        else:
            assert ours == f"[{e['lower_bound']}, {e['best_makespan']}] (limit)", line
