"""The shipped Bilge-Ulusoy references against the published values: our proven optima are
the literature's, and no bound or plan of ours contradicts a published (proven) optimum."""

from __future__ import annotations

import json

import pytest

from bench.references import load_references
from benchmarks.bu_proofs import PUBLISHED, originals
from tests.bench.conftest import SETS

BU = SETS / "bu"
REFS = load_references(BU)
PUB = {k: v for k, v in json.loads(PUBLISHED.read_text()).items() if not k.startswith("_")}


def test_every_original_has_a_published_value_and_a_reference() -> None:
    assert sorted(PUB) == sorted(originals()) and len(PUB) == 40
    assert set(originals()) <= set(REFS)


def test_ex11_is_96() -> None:
    assert REFS["EX11"]["best_makespan"] == 96 and REFS["EX11"]["status"] == "optimal"


@pytest.mark.parametrize("name", sorted(PUB))
def test_reference_agrees_with_the_literature(name: str) -> None:
    ref, best = REFS[name], PUB[name]["best"]  # best: proven optimal (Ham 2020, CP)
    assert ref["lower_bound"] <= best <= ref["best_makespan"]
    if ref["status"] == "optimal":
        assert ref["best_makespan"] == best
