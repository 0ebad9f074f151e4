"""The typed statistics: the flat form round-trips, a plugin's dict is converted or refused
naming the key, and a Result given a dict holds Statistics."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from instances.greedy import solve_greedy
from instances.model import Instance
from instances.result import Result
from instances.statistics import SearchStatistics, Statistics

SCALAR = st.one_of(
    st.none(), st.booleans(), st.integers(-(2**40), 2**40), st.floats(allow_nan=False), st.text()
)
EXTRA_KEY = st.text("abcdefghij_", min_size=1, max_size=8).filter(
    lambda k: not k.startswith("lb_") and k not in Statistics.__dataclass_fields__
)
COMMON = st.builds(
    Statistics,
    solver_status=st.none() | st.sampled_from(["OPTIMAL", "FEASIBLE"]),
    stopped_by=st.none() | st.sampled_from(["budget", "wall_clock"]),
    wall_cuts=st.lists(st.sampled_from(["sa", "search", "command"]), unique=True).map(tuple),
    work_used=st.none() | st.floats(0, 1e6),
    iterations=st.none() | st.integers(0, 10**6),
    incumbent_source=st.none() | st.sampled_from(["solver", "warm_start", ""]),
    lower_bound=st.none() | st.integers(0, 10**4),
    lb_parts=st.dictionaries(st.sampled_from(["chain", "route", "relax"]), st.integers(0, 99)),
    horizon=st.none() | st.integers(0, 10**4),
    extra=st.dictionaries(EXTRA_KEY, SCALAR, max_size=5),
)


@given(COMMON)
def test_the_flat_form_round_trips(stats: Statistics) -> None:
    assert Statistics.of(stats.as_dict()) == stats


def test_the_search_statistics_keep_sa_s_flat_names_and_order() -> None:
    search = SearchStatistics(10.0, 51, True, False, "array", history_current=(3.0,))
    flat = Statistics(stopped_by="budget", iterations=7, search=search).as_dict()
    keys = list(flat)
    head = ("penalty", "greedy_makespan", "station_orders", "early_resupply", "engine")
    assert keys[:6] == [*head, "iterations"]
    assert keys[-2:] == ["stopped_by", "search_agrees"] and "history_current" not in flat


@pytest.mark.parametrize(
    ("stats", "needle"),
    [
        ({"history": [1, 2]}, "stats['history'] is list, not a JSON scalar"),
        ({"iterations": "many"}, "stats['iterations'] must be an integer, got 'many'"),
        ({"iterations": True}, "stats['iterations'] must be an integer"),
        ({"stopped_by": 3}, "stats['stopped_by'] must be a string"),
        ({"lb_x": "7"}, "stats['lb_x'] must be a number"),
        ({3: 1}, "stats key 3 is not a string"),
    ],
)
def test_a_dict_that_does_not_fit_is_refused_naming_the_key(
    stats: dict[object, object], needle: str
) -> None:
    with pytest.raises(ValueError, match="^" + needle.replace("[", r"\[").replace("(", r"\(")):
        Statistics.of(stats)  # type: ignore[arg-type]


def test_extra_refuses_a_common_field_or_a_list() -> None:
    with pytest.raises(ValueError, match="common field"):
        Statistics(extra={"stopped_by": "budget"})
    with pytest.raises(ValueError, match="not a JSON scalar"):
        Statistics(extra={"x": [1]})  # type: ignore[dict-item]


def test_a_result_given_a_dict_holds_statistics(chain: Instance) -> None:
    import numpy as np

    res = solve_greedy(chain)
    got = Result(**{**res.__dict__, "stats": {"iterations": np.int64(4), "wall_cuts": "a,b"}})
    assert got.stats == Statistics(iterations=4, wall_cuts=("a", "b"))
    assert type(got.stats.iterations) is int
    assert got.to_json()["wall_cuts"] == "a,b" and got.to_json()["iterations"] == 4
    with pytest.raises(ValueError, match="stats must be a Statistics or a dict"):
        Result(**{**res.__dict__, "stats": [1]})
