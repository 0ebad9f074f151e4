"""The annealing loop's pluggable acceptance criterion."""

from __future__ import annotations

import math

import numpy as np
import pytest

from heuristics.acceptance import Metropolis


def test_improvements_are_accepted_without_a_draw() -> None:
    rng = np.random.default_rng(0)
    before = rng.bit_generator.state
    assert Metropolis().accept(-1.0, 5.0, rng)
    assert rng.bit_generator.state == before  # the reference order of draws depends on it


def test_equal_moves_are_always_accepted() -> None:
    rng = np.random.default_rng(1)
    assert all(Metropolis().accept(0.0, 1.0, rng) for _ in range(200))


@pytest.mark.parametrize("delta, temperature", [(math.inf, 10.0), (1.0, 0.0), (3.0, -1.0)])
def test_infinite_worsening_or_no_temperature_is_rejected(delta: float, temperature: float) -> None:
    assert not Metropolis().accept(delta, temperature, np.random.default_rng(2))


@pytest.mark.parametrize("delta, temperature", [(1.0, 1.0), (5.0, 2.0), (0.5, 4.0)])
def test_worsening_is_accepted_with_probability_exp_minus_delta_over_t(
    delta: float, temperature: float
) -> None:
    rng, n = np.random.default_rng(3), 20_000
    rate = sum(Metropolis().accept(delta, temperature, rng) for _ in range(n)) / n
    p = math.exp(-delta / temperature)
    assert abs(rate - p) <= 4 * math.sqrt(p * (1 - p) / n)
