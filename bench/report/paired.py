"""Paired statistics for the reproduction's verdicts.

Every scheme at one seed shares its instance and its channel trace, so a claim is judged on
the per-seed differences ``d_i``: the paired Student-t 95% confidence interval of their mean
(``mean ± t_{0.975, n-1} s / sqrt(n)``) with its two-sided p-value, and the exact two-sided
sign test (binomial, ties left out) as a check that does not assume normality. The verdict
rules: a numeric claim is reproduced when the paper's number lies inside the CI and refuted
when outside (the row says by how much); a directional claim is reproduced when the CI lies
on the claimed side of 0, refuted when on the other, unresolved when it contains 0.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

REPRODUCED, REFUTED, UNRESOLVED, NOT_RUN = "reproduced", "refuted", "unresolved", "not run"


@dataclass(frozen=True)
class Paired:
    """The paired test of one set of per-seed differences."""

    n: int
    mean: float
    half: float  # 95% CI half-width (nan for n < 2)
    p_t: float  # two-sided paired-t p-value (nan for n < 2)
    wins: int  # differences > 0
    losses: int  # differences < 0
    p_sign: float  # exact two-sided sign test over the non-zero differences

    @property
    def lo(self) -> float:
        return self.mean - self.half

    @property
    def hi(self) -> float:
        return self.mean + self.half

    @property
    def has_ci(self) -> bool:
        return self.n >= 2 and not math.isnan(self.half)

    def text(self, scale: float = 1.0, unit: str = "", digits: int = 1) -> str:
        """``+12.3 ± 4.5 unit (paired t, n = 20, p = 0.001; sign 15+/5-, p = 0.04)``; a single
        seed has no CI and says so (never '± 0')."""
        m = f"{scale * self.mean:+.{digits}f}"
        if not self.has_ci:
            return f"{m}{unit} (n = {self.n}, no CI)"
        return (
            f"{m} ± {scale * self.half:.{digits}f}{unit} (paired t, n = {self.n}, "
            f"{p_text(self.p_t)}; sign {self.wins}+/{self.losses}-, {p_text(self.p_sign)})"
        )


def p_text(p: float) -> str:
    """``p = 0.012``, ``p < 0.001``."""
    if math.isnan(p):
        return "p = -"
    return "p < 0.001" if p < 0.001 else f"p = {p:.3f}"


def sign_test(wins: int, losses: int) -> float:
    """Exact two-sided sign-test p-value: P(a Binomial(n, 1/2) count as far from n/2)."""
    n = wins + losses
    if n == 0:
        return 1.0
    k = min(wins, losses)
    tail = sum(math.comb(n, i) for i in range(k + 1)) / 2.0**n
    return min(1.0, 2.0 * tail)


def paired(diffs: Iterable[float]) -> Paired:
    """The paired test of ``diffs`` (NaNs dropped)."""
    d = np.asarray([float(x) for x in diffs], dtype=float)
    d = d[~np.isnan(d)]
    n = len(d)
    wins, losses = int((d > 0).sum()), int((d < 0).sum())
    if n == 0:
        return Paired(0, math.nan, math.nan, math.nan, 0, 0, 1.0)
    mean = float(d.mean())
    if n < 2:
        return Paired(n, mean, math.nan, math.nan, wins, losses, sign_test(wins, losses))
    sd = float(d.std(ddof=1))
    from scipy import stats  # imported by a report only (CLI start-up, issue 27)

    t = float(stats.t.ppf(0.975, n - 1))
    half = t * sd / math.sqrt(n)
    if sd == 0.0:
        p = 1.0 if mean == 0.0 else 0.0
    else:
        p = float(2.0 * stats.t.sf(abs(mean) / (sd / math.sqrt(n)), n - 1))
    return Paired(n, mean, half, p, wins, losses, sign_test(wins, losses))


def locate(test: Paired, target: float) -> tuple[str, float]:
    """A numeric claim: reproduced if ``target`` lies inside the CI, else refuted; and the
    distance from ``target`` to the nearer CI end (0 inside; NaN without a CI)."""
    if not test.has_ci:
        return UNRESOLVED, math.nan
    if test.lo <= target <= test.hi:
        return REPRODUCED, 0.0
    return REFUTED, min(abs(target - test.lo), abs(target - test.hi))


def direction(test: Paired, sign: int = 1) -> str:
    """A directional claim (the mean difference is > 0 for ``sign`` = 1, < 0 for -1)."""
    if not test.has_ci:
        return UNRESOLVED
    if (test.lo > 0 and sign > 0) or (test.hi < 0 and sign < 0):
        return REPRODUCED
    if (test.hi < 0 and sign > 0) or (test.lo > 0 and sign < 0):
        return REFUTED
    return UNRESOLVED


def combine_all(verdicts: Sequence[str]) -> str:
    """A claim made of parts that must all hold: reproduced if every part is, refuted if any
    part is, else unresolved."""
    if not verdicts or NOT_RUN in verdicts:
        return NOT_RUN
    if all(v == REPRODUCED for v in verdicts):
        return REPRODUCED
    return REFUTED if REFUTED in verdicts else UNRESOLVED


def combine_any(verdicts: Sequence[str]) -> str:
    """A claim that one part suffices to show: reproduced if any part is, refuted if every
    part is, else unresolved."""
    if not verdicts or NOT_RUN in verdicts:
        return NOT_RUN
    if REPRODUCED in verdicts:
        return REPRODUCED
    return REFUTED if all(v == REFUTED for v in verdicts) else UNRESOLVED
