"""The paired statistics of the verdicts: paired t CI and p, the exact sign test, and the
verdict rules (bench/report/paired.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from bench.report.paired import (
    combine_all,
    combine_any,
    direction,
    locate,
    paired,
    sign_test,
)

diffs = st.lists(
    st.floats(-1e3, 1e3, allow_nan=False).map(lambda x: round(x, 3)), min_size=2, max_size=30
)


@settings(max_examples=60, deadline=None)
@given(diffs)
def test_paired_t_matches_scipy(d: list[float]) -> None:
    t = paired(d)
    a = np.asarray(d)
    assert t.n == len(d) and t.mean == pytest.approx(a.mean(), abs=1e-9)
    if a.std(ddof=1) > 1e-9:
        ref = stats.ttest_1samp(a, 0.0)
        assert t.p_t == pytest.approx(ref.pvalue, rel=1e-6, abs=1e-12)
        lo, hi = ref.confidence_interval(0.95)
        assert (t.lo, t.hi) == (pytest.approx(lo, abs=1e-6), pytest.approx(hi, abs=1e-6))
    assert t.wins == int((a > 0).sum()) and t.losses == int((a < 0).sum())


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 40), st.integers(0, 40))
def test_sign_test_is_the_exact_binomial(wins: int, losses: int) -> None:
    p = sign_test(wins, losses)
    if wins + losses == 0:
        assert p == 1.0
    else:
        ref = stats.binomtest(wins, wins + losses, 0.5).pvalue
        assert p == pytest.approx(ref, rel=1e-9)


def test_known_values_and_a_single_seed() -> None:
    t = paired([1.0, 2.0, 3.0])
    assert t.mean == 2.0 and t.half == pytest.approx(4.303 / math.sqrt(3), rel=1e-4)
    assert sign_test(5, 0) == pytest.approx(2 / 32)
    one = paired([4.0])
    assert not one.has_ci and "± 0" not in one.text() and "no CI" in one.text()
    assert locate(one, 4.0)[0] == "unresolved" and direction(one) == "unresolved"
    same = paired([2.0, 2.0, 2.0])
    assert same.half == 0.0 and same.p_t == 0.0 and direction(same) == "reproduced"
    assert paired([float("nan"), 1.0, 3.0]).n == 2


def test_numeric_and_directional_verdicts() -> None:
    t = paired([40.0, 45.0, 50.0, 42.0, 48.0])  # mean 45, CI about [40.1, 49.9]
    assert locate(t, 45.0) == ("reproduced", 0.0)
    verdict, by = locate(t, 54.42)
    assert verdict == "refuted" and by == pytest.approx(54.42 - t.hi)
    assert direction(t) == "reproduced" and direction(t, -1) == "refuted"
    assert direction(paired([-1.0, 1.0, 0.5, -0.5])) == "unresolved"
    assert combine_all(["reproduced", "reproduced"]) == "reproduced"
    assert combine_all(["reproduced", "unresolved"]) == "unresolved"
    assert combine_all(["reproduced", "refuted"]) == "refuted"
    assert combine_any(["refuted", "reproduced"]) == "reproduced"
    assert combine_any(["refuted", "unresolved"]) == "unresolved"
    assert combine_any(["refuted", "refuted"]) == "refuted"
    assert combine_all([]) == combine_any(["not run"]) == "not run"


def test_text_names_test_n_and_p() -> None:
    text = paired([1.0, 2.0, 3.0, 4.0, 5.0]).text(unit="%")
    assert text.startswith("+3.0 ± ") and "paired t, n = 5" in text and "sign 5+/0-" in text
    assert "p = 0.0" in text or "p < 0.001" in text
