"""heuristics.incremental: the FCFS ready-time rule and the fast evaluator pass.

The relaxed per-AGV timing (``SeqTimer``) is compared against the evaluator in
``test_lns.py``, where the LNS state that uses it is built."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from heuristics.incremental import FastEvaluator, fcfs_ready
from instances.evaluate import evaluate_times
from instances.greedy import greedy_plan
from tests.strategies import small_instances


def test_fcfs_ready_waits_for_earlier_inputs_only() -> None:
    jobs = [(0, 1, 9), (5, 2, 20), (3, 7, 14)]
    assert fcfs_ready(jobs, 4, 4, 2) == 14 + 2  # inputs 0 and 3 come first: free at 14
    assert fcfs_ready(jobs, 1, 4, 2) == 9 + 2  # only input 0 comes first
    assert fcfs_ready([], 6, 0, 3) == 6 + 3  # an idle station starts at the input
    assert fcfs_ready([(3, 2, 30)], 3, 5, 1) == 31  # a tie goes to the smaller id
    assert fcfs_ready([(3, 8, 30)], 3, 5, 1) == 4


@given(
    jobs=st.lists(st.tuples(st.integers(0, 50), st.integers(0, 30), st.integers(0, 99))),
    inp=st.integers(0, 50),
    m=st.integers(0, 30),
    t_p=st.integers(0, 5),
)
def test_fcfs_ready_is_monotone_and_at_least_input_plus_processing(
    jobs: list[tuple[int, int, int]], inp: int, m: int, t_p: int
) -> None:
    r = fcfs_ready(jobs, inp, m, t_p)
    assert r >= inp + t_p
    assert fcfs_ready(jobs, inp + 1, m, t_p) >= r  # a later input is never ready earlier


@settings(max_examples=20, deadline=None)
@given(inst=small_instances(max_agents=3, max_tasks=8))
def test_fast_evaluator_equals_the_evaluator(inst) -> None:  # type: ignore[no-untyped-def]
    plan = greedy_plan(inst)
    fast, ref = FastEvaluator(inst, None)(plan), evaluate_times(inst, plan)
    assert fast == ref
