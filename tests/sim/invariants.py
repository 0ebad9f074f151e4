"""Independent checks of a recorded episode (positions + event log + task record).

Asserted on every episode the simulator tests run: moves only to 4-neighbour free cells;
stock never negative (and within capacity at pickup); every task delivered exactly once, at
an access cell of its delivery station, never before its product is ready; no pickup before
release; station jobs never overlap, start after their input, and last t_p.
"""

from __future__ import annotations

import itertools
from collections import Counter

from instances.model import Instance
from sim.episode import EpisodeResult


def check_invariants(inst: Instance, res: EpisodeResult, fcfs: bool = True) -> None:
    assert res.positions is not None and res.events is not None, "record_events needed"
    _check_moves(inst, res)
    _check_tasks(inst, res)
    _check_stock(inst, res)
    _check_stations(inst, res, fcfs)


def _check_moves(inst: Instance, res: EpisodeResult) -> None:
    pos = res.positions
    assert pos is not None
    w = inst.width
    for t in range(pos.shape[0]):
        for k, c in enumerate(pos[t].tolist()):
            assert inst.is_free(inst.unflat(c)), f"slot {t}: AGV {k} on non-free cell {c}"
            if t:
                p = int(pos[t - 1, k])
                d = abs(p % w - c % w) + abs(p // w - c // w)
                assert d <= 1, f"slot {t}: AGV {k} jumped {p} -> {c}"
    assert [inst.flat(a.start) for a in inst.agents] == pos[0].tolist()


def _check_tasks(inst: Instance, res: EpisodeResult) -> None:
    a, rec, pos = inst.arrays, res.tasks, res.positions
    assert res.events is not None and pos is not None
    delivered = Counter(e["task"] for e in res.events if e["event"] == "deliver")
    picked = Counter(e["task"] for e in res.events if e["event"] == "pickup")
    done = res.metrics["tasks_done"]
    assert sum(delivered.values()) == done
    assert all(v == 1 for v in delivered.values()), "a task delivered twice"
    assert all(v == 1 for v in picked.values()), "a task picked up twice"
    if not res.metrics["failed"]:
        assert done == inst.n_tasks
        assert res.metrics["makespan"] == max(rec.delivered)
    access = [{inst.flat(c) for c in cells} for cells in inst.access_cells]
    for m in range(inst.n_tasks):
        if rec.picked[m] < 0:
            assert rec.delivered[m] < 0
            continue
        k = rec.agent[m]
        assert rec.picked[m] >= a.release[m], f"task {m} picked before its release"
        assert 0 <= rec.ready[m] <= rec.picked[m], f"task {m} picked before ready"
        assert int(pos[rec.picked[m], k]) in access[a.pickup[m]]
        if rec.delivered[m] >= 0:
            assert rec.delivered[m] >= rec.picked[m]
            assert int(pos[rec.delivered[m], k]) in access[a.delivery[m]]
            up = a.upstream[m]
            if up >= 0:
                assert rec.input_time[m] == rec.delivered[up]
        if a.upstream[m] < 0:
            assert rec.input_time[m] == a.release[m]


def _check_stock(inst: Instance, res: EpisodeResult) -> None:
    a = inst.arrays
    assert res.events is not None
    assert res.metrics["stock_violations"] == 0
    for e in res.events:
        if "stock" in e:
            assert e["stock"] >= 0, f"negative stock: {e}"
        if e["event"] == "pickup":
            cap = inst.agents[e["agv"]].capacity
            assert e["stock"] + a.d_plus[e["task"]] <= cap
            assert e["stock"] >= a.d_minus[e["task"]]
    assert all(q >= 0 for q in res.per_agent["final_stock"])


def _check_stations(inst: Instance, res: EpisodeResult, fcfs: bool) -> None:
    a, rec = inst.arrays, res.tasks
    by_station: dict[int, list[int]] = {}
    for m in range(inst.n_tasks):
        if rec.start[m] >= 0:
            assert rec.start[m] >= rec.input_time[m] >= 0
            assert rec.ready[m] == rec.start[m] + a.t_p[m]
            by_station.setdefault(a.pickup[m], []).append(m)
    for s, ms in by_station.items():
        ms.sort(key=lambda m: rec.start[m])
        for x, y in itertools.pairwise(ms):
            assert rec.start[y] >= rec.ready[x], f"station {s}: jobs {x}, {y} overlap"
        if fcfs:
            assert ms == sorted(ms, key=lambda m: (rec.input_time[m], m)), f"station {s} not FCFS"
