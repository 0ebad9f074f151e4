"""The annealing loop's pluggable acceptance criterion and stopping rules."""

from __future__ import annotations

import math

import numpy as np
import pytest

from heuristics.acceptance import (
    AnyStop,
    IterationStop,
    Metropolis,
    Progress,
    TemperatureStop,
    TimeStop,
)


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


def test_stop_rules_at_their_boundaries() -> None:
    at = Progress(iteration=10, temperature=0.5, elapsed=2.0)
    assert TemperatureStop(0.5).should_stop(at) and not TemperatureStop(0.4).should_stop(at)
    assert IterationStop(10).should_stop(at) and not IterationStop(11).should_stop(at)
    assert TimeStop(2.0).should_stop(at) and not TimeStop(2.5).should_stop(at)


def test_any_stop_stops_when_one_rule_does() -> None:
    at = Progress(iteration=3, temperature=9.0, elapsed=0.1)
    never = (TemperatureStop(1.0), TimeStop(60.0))
    assert not AnyStop(never).should_stop(at)
    assert AnyStop((*never, IterationStop(3))).should_stop(at)
    assert not AnyStop(()).should_stop(at)
