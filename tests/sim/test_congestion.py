"""Space-time congestion maps: counts against brute force, penalised keys, own-route removal."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from sim.congestion import EdgeServer, extend, occupancy, penalised

N = 12


routes_st = st.lists(
    st.one_of(
        st.none(),
        st.tuples(st.integers(0, 6), st.lists(st.integers(0, N - 1), min_size=1, max_size=10)),
    ),
    min_size=1,
    max_size=6,
)


@given(routes=routes_st, t=st.integers(0, 8), horizon=st.integers(1, 8), hold=st.integers(0, 3))
def test_occupancy_matches_brute_force(routes, t, horizon, hold) -> None:  # type: ignore[no-untyped-def]
    ext = [None if r is None else (min(r[0], t), extend(r[1], hold)) for r in routes]
    counts = occupancy(ext, t, horizon, N)
    want = np.zeros((horizon, N), dtype=np.int64)
    for r in ext:
        if r is None:
            continue
        t0, cells = r
        for s in range(t, t + horizon):
            i = s - t0
            if 0 <= i < len(cells):
                want[s - t, cells[i]] += 1
    assert (counts == want).all()
    pen = penalised(counts, t, 2)
    assert pen == {
        s * N + c for s in range(t, t + horizon) for c in range(N) if want[s - t, c] >= 2
    }


def test_server_snapshot_and_own_removal() -> None:
    srv = EdgeServer(n_agents=3, n_cells=N, horizon=4, hold=1, threshold=2)
    srv.receive(0, 5, 5, [1, 2, 3])
    srv.receive(1, 5, 5, [0, 2, 3])
    srv.receive(2, 4, 4, [7, 7, 2])
    snap = srv.snapshot(5)
    assert snap.counts[0, 1] == 1 and snap.counts[1, 2] == 3  # slot 6: cell 2 x3 (AGV 2 holds)
    assert snap.position(0, 7) == 3 and snap.position(0, 8) == 3 and snap.position(0, 9) == -1
    assert 6 * N + 2 in snap.pen and 6 * N + 2 in snap.pen_plus
    # AGV 0 sees cell 2 at slot 6 with 2 others: still penalised; at slot 7 cell 3 (0, 1 and
    # AGV 0 itself) holds 2 with AGV 0, only 1 other: not penalised for AGV 0.
    mine = snap.penalised_for(0)
    assert 6 * N + 2 in mine
    assert 7 * N + 3 in snap.pen and 7 * N + 3 not in mine
    assert srv.age(2, 9) == 5 and srv.age(0, 5) == 0


@settings(max_examples=30, deadline=None)
@given(
    sends=st.lists(
        st.tuples(
            st.integers(0, 3),
            st.lists(st.integers(0, N - 1), min_size=1, max_size=15),
        ),
        min_size=1,
        max_size=12,
    )
)
def test_receive_all_equals_one_receive_per_agent(sends: list[tuple[int, list[int]]]) -> None:
    """Slot by slot (distinct AGVs per slot), the batched write gives the same server."""
    one = EdgeServer(n_agents=4, n_cells=N, horizon=5, hold=2, threshold=2)
    batch = EdgeServer(n_agents=4, n_cells=N, horizon=5, hold=2, threshold=2)
    for t in range(3):
        slot = {k: cells for k, cells in sends[t::3]}  # a slot's senders, each once
        for k, cells in slot.items():
            one.receive(k, t, t, cells)
        batch.receive_all(t, list(slot), list(slot.values()))
        for s in (t, t + 2):
            assert np.array_equal(one.counts(s), batch.counts(s))
        assert one.routes == batch.routes and one.received_at == batch.received_at
        assert one.snapshot(t).pen == batch.snapshot(t).pen


@settings(max_examples=40, deadline=None)
@given(
    sends=st.lists(st.tuples(st.integers(0, 4), st.integers(0, 30)), max_size=12),
    k=st.integers(0, 4),
    later=st.integers(0, 20),
)
def test_route_ages_against_brute_force(sends: list[tuple[int, int]], k: int, later: int) -> None:
    """The age of the other AGVs' routes in a snapshot: sum and count over every route ever
    received but AGV k's own, each ``t - reception slot`` (issue 25: under downlink=all the
    map is fresh but these ages are not)."""
    srv = EdgeServer(n_agents=5, n_cells=N, horizon=4, hold=1, threshold=2)
    last: dict[int, int] = {}
    for agv, slot in sorted(sends, key=lambda s: s[1]):
        srv.receive(agv, slot, slot, [agv])
        last[agv] = slot
    now = max(last.values(), default=0)
    snap = srv.snapshot(now)
    t = now + later
    ages = [t - s for j, s in last.items() if j != k]
    assert snap.route_ages(k, t) == (sum(ages), len(ages))
