"""MAPD problem files and task streams: .pd parsing and its one-line errors, reachability,
seeded task streams and start cells."""

from __future__ import annotations

from importlib import resources

import numpy as np
import pytest

from instances.errors import InputError
from instances.maps import parse_map, shipped_map
from instances.pd import parse_pd
from sim.mapd import MapdProblem, start_cells, task_stream

MAP = "height 3\nwidth 5\nmap\n.....\n..@..\n.....\n"


def small(pd: str) -> MapdProblem:
    gm = parse_map(MAP)
    return MapdProblem.of(gm, parse_pd(pd, gm))


def warehouse() -> MapdProblem:
    gm = shipped_map("warehouse.map")
    text = resources.files("instances").joinpath("maps", "warehouse.map.pd").read_text()
    return MapdProblem.of(gm, parse_pd(text, gm))


def test_marks_to_flat_cells() -> None:
    prob = small("pd...\n..@..\ne...s\n")
    assert prob.pickups == (0, 14) and prob.deliveries == (1, 14) and prob.parking == (10,)
    assert prob.endpoints == frozenset({0, 1, 10, 14})


@pytest.mark.parametrize(
    ("pd", "message"),
    [
        ("dd...\n..@..\n....e\n", "no pickup marks"),
        ("pp...\n..@..\n....e\n", "no delivery marks"),
        ("s....\n..@..\n.....\n", "different delivery"),
        ("pd...\n..@..\n", "2 rows, the map has 3"),
        ("pd...\n.....\n.....\n", "blocked map cell"),
        ("pd..T\n..@..\n.....\n", "obstacle the map does not have"),
        ("pdx..\n..@..\n.....\n", "unknown mark 'x'"),
    ],
)
def test_bad_pd_is_one_input_error(pd: str, message: str) -> None:
    with pytest.raises(InputError, match=message) as e:
        small(pd)
    assert e.value.field == "pd" and "\n" not in e.value.one_line()


def test_unreachable_mark_is_rejected() -> None:
    walled = "height 3\nwidth 5\nmap\n...@.\n...@.\n...@.\n"
    gm = parse_map(walled)
    with pytest.raises(InputError, match="unreachable"):
        MapdProblem.of(gm, parse_pd("p..@d\n...@.\n...@.\n", gm))


def test_task_stream_is_seeded_and_follows_the_frequency() -> None:
    prob = warehouse()
    a = task_stream(prob, 40, 1.0, np.random.default_rng(3))
    b = task_stream(prob, 40, 1.0, np.random.default_rng(3))
    assert a == b and [t.appear for t in a] == list(range(40))
    assert all(t.pickup != t.delivery for t in a)
    assert all(t.pickup in prob.pickups and t.delivery in prob.deliveries for t in a)
    half = task_stream(prob, 6, 0.5, np.random.default_rng(0))
    assert [t.appear for t in half] == [0, 2, 4, 6, 8, 10]
    two = task_stream(prob, 5, 2.0, np.random.default_rng(0))
    assert [t.appear for t in two] == [0, 0, 1, 1, 2]


def test_start_cells_are_distinct_non_task_endpoints_first() -> None:
    prob = warehouse()
    starts = start_cells(prob, 50, np.random.default_rng(0))
    assert len(set(starts)) == 50 and set(starts) == set(prob.parking)
    more = start_cells(prob, 60, np.random.default_rng(0))
    assert len(set(more)) == 60 and set(prob.parking) < set(more) <= prob.endpoints
    with pytest.raises(InputError, match="endpoints"):
        start_cells(prob, 1000, np.random.default_rng(0))
