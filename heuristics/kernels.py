"""Compiled kernels of the array-based SA/LNS engine (:mod:`heuristics.arraystate`).

Each kernel is the array translation of one piece of the reference path: the evaluator pass
of :func:`instances.evaluate.evaluate_times` restricted to the search's plan space (stations
first-come-first-served, resupply by need), :meth:`heuristics.incremental.SeqTimer.retime` /
``try_insert`` and the destroy / repair / refresh steps of :mod:`heuristics.lns`. They do
the same arithmetic in the same order, so for one seed the engine returns the reference
path's plan (tested in ``tests/heuristics/test_kernels.py``). Randomness stays outside: the
caller draws from its ``numpy.random.Generator`` in the reference order and passes the draws in.

Data layout (all int64 unless said so):

- ``ti[row, m]``: per-task constants, rows named by the ``T_*`` constants below.
- ``ag[row, k]``: per-AGV start time, start stock and capacity (``A_*``).
- ``dist``, ``via``: node-to-node distance and resupply-detour cost; ``rows0`` / ``vrows0``:
  the same from each AGV's start (row k), used before its first task.
- ``st_offs`` / ``st_list``: the planned tasks of each station (CSR).
- ``x[row, m]``: the mutable search state (``X_*``): AGV, ready / delivery / stock-after
  estimates, input time, and the row ``X_FLAT`` holding all sequences back to back, AGV k's
  at ``flat[offs[k]:offs[k + 1]]``; ``key`` (float64): the topological keys of
  :mod:`heuristics.lns`.

numba compiles them when it is installed (a project dependency); without it they run as
plain Python, which is slow but gives the same results.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np

F = TypeVar("F", bound=Callable[..., Any])

try:
    from numba import njit as _njit

    def jit(fn: F) -> F:
        return _njit(cache=True, nogil=True)(fn)  # type: ignore[return-value]

    def inline(fn: F) -> F:
        # inlined into the caller: a call with many array arguments costs a reference-count
        # update per array, which in the hot loops cost more than the work
        return _njit(cache=True, nogil=True, inline="always")(fn)  # type: ignore[return-value]

    COMPILED = True
except ImportError:  # pragma: no cover - numba is a dependency; kept for a broken install

    def jit(fn: F) -> F:
        return fn

    inline = jit

    COMPILED = False

try:  # numba's own draw routines (not its public API), as its Generator methods call them
    from numba.np.random.random_methods import buffered_bounded_lemire_uint32, random_interval

    @inline
    def permutation(rng: np.random.Generator, n: int) -> np.ndarray:
        """``rng.permutation(n)``, the same draws: numpy's Fisher-Yates of ``arange(n)`` (swap
        ``i`` with ``random_interval(i)``, ``i = n - 1 .. 1``). numba's own method goes
        through the n-d shuffle (swapaxes, transpose, hashing): 3.8 s of the cold compile."""
        out = np.arange(n)
        for i in range(n - 1, 0, -1):
            j = np.intp(random_interval(rng.bit_generator, i))
            out[i], out[j] = out[j], out[i]
        return out

    @inline
    def integer(rng: np.random.Generator, low: int, high: int) -> int:
        """``rng.integers(low, high)`` for ``0 < high - low <= 2**32``, the same draws
        (numpy's 32-bit Lemire rejection; none for a single value), without the checks and
        array fill of numba's method (1.2 s of the cold compile)."""
        span = high - 1 - low
        if span == 0:
            return low
        return low + int(buffered_bounded_lemire_uint32(rng.bit_generator, span))

except ImportError:  # pragma: no cover - no numba, or one that moved them: the methods

    @inline
    def permutation(rng: np.random.Generator, n: int) -> np.ndarray:
        return rng.permutation(n)

    @inline
    def integer(rng: np.random.Generator, low: int, high: int) -> int:
        return int(rng.integers(low, high))


NEG = -np.inf
POS = np.inf


# Element loops instead of slice assignment (``a[:] = b``): numba's array setitem compiles a
# broadcasting check whose error message (string formatting) took 2.9 s of the cold compile,
# and the three row copies of refresh 2 s more.
@inline
def copy1(dst: np.ndarray, src: np.ndarray) -> None:
    """``dst[:] = src`` for 1-d arrays of one length."""
    for i in range(dst.shape[0]):
        dst[i] = src[i]


@inline
def copy2(dst: np.ndarray, src: np.ndarray) -> None:
    """``dst[:, :] = src`` for 2-d arrays of one shape."""
    for i in range(dst.shape[0]):
        for j in range(dst.shape[1]):
            dst[i, j] = src[i, j]


@inline
def fill1(dst: np.ndarray, value: int) -> None:
    """``dst[:] = value``."""
    for i in range(dst.shape[0]):
        dst[i] = value


# rows of ti
T_PICK, T_DELIV, T_TP, T_DPLUS, T_DMINUS, T_UP, T_DOWN = 0, 1, 2, 3, 4, 5, 6
T_LIMIT, T_LEG, T_FIXED, T_HASFIX, T_PLANNED, T_MU = 7, 8, 9, 10, 11, 12
N_T = 13
# rows of ag
A_T0, A_Q0, A_CAP, A_RESUPPLY = 0, 1, 2, 3
N_A = 4
# rows of x
X_AGENT, X_READY, X_DELIV, X_QAFTER, X_INP, X_FLAT = 0, 1, 2, 3, 4, 5
N_X = 6
# rows of the evaluator's work array
E_READY, E_DELIV, E_QAFTER, E_START, E_ARRIVE, E_WAIT, E_INPLAN = 0, 1, 2, 3, 4, 5, 6
N_E = 7


# --------------------------------------------------------------------------- evaluator
@inline
def _heap_push(heap: np.ndarray, size: int, item: int) -> int:
    i = size
    heap[i] = item
    while i > 0:
        parent = (i - 1) >> 1
        if heap[parent] <= item:
            break
        heap[i] = heap[parent]
        i = parent
    heap[i] = item
    return size + 1


@inline
def _heap_pop(heap: np.ndarray, size: int) -> int:
    top = heap[0]
    size -= 1
    last = heap[size]
    i = 0
    while True:
        c = 2 * i + 1
        if c >= size:
            break
        if c + 1 < size and heap[c + 1] < heap[c]:
            c += 1
        if heap[c] >= last:
            break
        heap[i] = heap[c]
        i = c
    if size > 0:
        heap[i] = last
    return top


@jit
def evaluate_fcfs(
    flat: np.ndarray,
    offs: np.ndarray,
    ti: np.ndarray,
    ag: np.ndarray,
    dist: np.ndarray,
    via: np.ndarray,
    rows0: np.ndarray,
    vrows0: np.ndarray,
    free0: np.ndarray,
    e: np.ndarray,
) -> tuple[int, int, int, int, bool]:
    """The evaluator's event pass (FCFS stations, resupply by need) over the sequences.

    Fills ``e`` (rows ``E_*``; -1 for tasks not in the plan) and returns ``(makespan,
    stock violations, tardiness violations, excess tardiness beyond tau, deadlock)``.
    """
    n = ti.shape[1]
    n_agents = offs.shape[0] - 1
    for r in range(N_E):
        fill1(e[r], -1)
    inplan = e[E_INPLAN]
    for i in range(offs[n_agents]):
        inplan[flat[i]] = 1
    heap = np.empty(n + 1, dtype=np.int64)
    size = 0
    for i in range(offs[n_agents]):
        m = flat[i]
        if ti[T_HASFIX, m]:
            size = _heap_push(heap, size, ti[T_FIXED, m] * n + m)
    free = free0.copy()
    idx = offs[:n_agents].copy()
    t_ag = ag[A_T0].copy()
    q_ag = ag[A_Q0].copy()
    node_ag = np.full(n_agents, -1, dtype=np.int64)
    n_stock = 0
    for k in range(n_agents):
        size, n_stock = _advance(k, flat, offs, ti, ag, dist, via, rows0, vrows0, e, heap, size,
                                 idx, t_ag, q_ag, node_ag, n_stock)  # fmt: skip
    while size > 0:
        item = _heap_pop(heap, size)
        size -= 1
        t, m = item // n, item % n
        s = ti[T_PICK, m]
        st = free[s] if free[s] > t else t
        e[E_START, m] = st
        free[s] = st + ti[T_TP, m]
        e[E_READY, m] = free[s]
        k = e[E_WAIT, m]
        if k >= 0:
            e[E_WAIT, m] = -1
            size, n_stock = _advance(k, flat, offs, ti, ag, dist, via, rows0, vrows0, e, heap,
                                     size, idx, t_ag, q_ag, node_ag, n_stock)  # fmt: skip
    deadlock = False
    for k in range(n_agents):
        if idx[k] < offs[k + 1]:
            deadlock = True
    makespan, n_tardy, excess = 0, 0, 0
    for i in range(offs[n_agents]):
        m = flat[i]
        d = e[E_DELIV, m]
        if d > makespan:
            makespan = d
        if d >= 0 and d > ti[T_LIMIT, m]:
            n_tardy += 1
            excess += d - ti[T_LIMIT, m]
    return makespan, n_stock, n_tardy, excess, deadlock


@inline
def _advance(
    k: int,
    flat: np.ndarray,
    offs: np.ndarray,
    ti: np.ndarray,
    ag: np.ndarray,
    dist: np.ndarray,
    via: np.ndarray,
    rows0: np.ndarray,
    vrows0: np.ndarray,
    e: np.ndarray,
    heap: np.ndarray,
    size: int,
    idx: np.ndarray,
    t_ag: np.ndarray,
    q_ag: np.ndarray,
    node_ag: np.ndarray,
    n_stock: int,
) -> tuple[int, int]:
    """AGV k goes on through its sequence until a product is not ready (evaluator's advance)."""
    i, t, q, node = idx[k], t_ag[k], q_ag[k], node_ag[k]
    cap = ag[A_CAP, k]
    end = offs[k + 1]
    while i < end:
        m = flat[i]
        if e[E_ARRIVE, m] < 0:
            p = ti[T_PICK, m]
            dp, dm = ti[T_DPLUS, m], ti[T_DMINUS, m]
            if q + dp > cap or q < dm:
                travel = vrows0[k, p] if node < 0 else via[node, p]
                if ag[A_RESUPPLY, k]:
                    q = cap - dp
            else:
                travel = rows0[k, p] if node < 0 else dist[node, p]
            e[E_ARRIVE, m] = t + travel
            if q + dp > cap or q < dm:
                n_stock += 1
        r = e[E_READY, m]
        if r < 0:
            e[E_WAIT, m] = k
            break
        dep = e[E_ARRIVE, m] if e[E_ARRIVE, m] > r else r
        t = dep + ti[T_LEG, m]
        e[E_DELIV, m] = t
        q -= ti[T_DMINUS, m]
        e[E_QAFTER, m] = q
        nxt = ti[T_DOWN, m]
        if nxt >= 0 and e[E_INPLAN, nxt] > 0:
            size = _heap_push(heap, size, t * ti.shape[1] + nxt)
        node = ti[T_DELIV, m]
        i += 1
    idx[k], t_ag[k], q_ag[k], node_ag[k] = i, t, q, node
    return size, n_stock


# --------------------------------------------------------------------------- sequence timing
@inline
def retime(
    k: int,
    i: int,
    x: np.ndarray,
    offs: np.ndarray,
    ti: np.ndarray,
    ag: np.ndarray,
    dist: np.ndarray,
    via: np.ndarray,
    rows0: np.ndarray,
    vrows0: np.ndarray,
) -> None:
    """Re-time AGV k's sequence from position ``i`` on, ready times held (SeqTimer.retime)."""
    flat, deliv, qafter, ready = x[X_FLAT], x[X_DELIV], x[X_QAFTER], x[X_READY]
    base, end = offs[k], offs[k + 1]
    if i == 0:
        t, q, node = ag[A_T0, k], ag[A_Q0, k], -1
    else:
        prev = flat[base + i - 1]
        t, q, node = deliv[prev], qafter[prev], ti[T_DELIV, prev]
    cap = ag[A_CAP, k]
    for pos in range(base + i, end):
        j = flat[pos]
        p, dp, dm = ti[T_PICK, j], ti[T_DPLUS, j], ti[T_DMINUS, j]
        if q + dp > cap or q < dm:
            t += vrows0[k, p] if node < 0 else via[node, p]
            q = cap - dp
        else:
            t += rows0[k, p] if node < 0 else dist[node, p]
        r = ready[j]
        t = (t if t > r else r) + ti[T_LEG, j]
        q -= dm
        deliv[j], qafter[j] = t, q
        node = ti[T_DELIV, j]


@inline
def _try_insert(
    k: int,
    i: int,
    m: int,
    ready_m: int,
    others: int,
    penalty: float,
    have_bound: bool,
    b0: float,
    b1: float,
    x: np.ndarray,
    offs: np.ndarray,
    ti: np.ndarray,
    ag: np.ndarray,
    dist: np.ndarray,
    via: np.ndarray,
    rows0: np.ndarray,
    vrows0: np.ndarray,
) -> tuple[bool, float, int]:
    """``(found, cost, tie)`` of inserting m before position i of AGV k (SeqTimer.try_insert)."""
    flat, deliv, qafter, ready = x[X_FLAT], x[X_DELIV], x[X_QAFTER], x[X_READY]
    base, end = offs[k], offs[k + 1]
    if i == 0:
        t, q, node = ag[A_T0, k], ag[A_Q0, k], -1
    else:
        prev = flat[base + i - 1]
        t, q, node = deliv[prev], qafter[prev], ti[T_DELIV, prev]
    cap = ag[A_CAP, k]
    p, dp, dm = ti[T_PICK, m], ti[T_DPLUS, m], ti[T_DMINUS, m]
    if q + dp > cap or q < dm:
        t += vrows0[k, p] if node < 0 else via[node, p]
        q = cap - dp
    else:
        t += rows0[k, p] if node < 0 else dist[node, p]
    t = (t if t > ready_m else ready_m) + ti[T_LEG, m]
    q -= dm
    t_m = t
    lim = ti[T_LIMIT, m]
    excess = t - lim if t > lim else 0
    shift = 0
    old_end = deliv[flat[end - 1]] if end > base else 0
    floor = others if others > old_end else old_end
    last = t
    if have_bound:
        c = (t if t > floor else floor) + penalty * excess
        if c > b0 or (c == b0 and t_m >= b1):
            return False, 0.0, 0
    node = ti[T_DELIV, m]
    for pos in range(base + i, end):
        j = flat[pos]
        pj, dpj, dmj = ti[T_PICK, j], ti[T_DPLUS, j], ti[T_DMINUS, j]
        if q + dpj > cap or q < dmj:
            t += vrows0[k, pj] if node < 0 else via[node, pj]
            q = cap - dpj
        else:
            t += rows0[k, pj] if node < 0 else dist[node, pj]
        r = ready[j]
        if ti[T_UP, j] == m and t_m + ti[T_TP, j] > r:
            r = t_m + ti[T_TP, j]  # lower bound: j's input is m's delivery
        t = (t if t > r else r) + ti[T_LEG, j]
        q -= dmj
        old = deliv[j]
        shift += t - old
        lj = ti[T_LIMIT, j]
        excess += (t - lj if t > lj else 0) - (old - lj if old > lj else 0)
        if t == old and q == qafter[j]:
            last = old_end
            break
        last = t
        if have_bound:
            c = (t if t > floor else floor) + penalty * excess
            tie = t_m + shift
            if c > b0 or (c == b0 and tie >= b1):
                return False, 0.0, 0
        node = ti[T_DELIV, j]
    return True, (last if last > others else others) + penalty * excess, t_m + shift


# --------------------------------------------------------------------------- state helpers
@inline
def input_of(m: int, x: np.ndarray, ti: np.ndarray) -> int:
    """m's input arrival: its planned upstream's (estimated) delivery, else the fixed one."""
    u = ti[T_UP, m]
    if u >= 0 and ti[T_PLANNED, u] and not ti[T_HASFIX, m]:
        return x[X_DELIV, u]
    return ti[T_FIXED, m]


@inline
def _fcfs_ready(
    m: int, inp: int, x: np.ndarray, ti: np.ndarray, st_offs: np.ndarray, st_list: np.ndarray
) -> int:
    """First-come-first-served ready time of m among the placed tasks of its station."""
    s = ti[T_PICK, m]
    free = 0
    for q in range(st_offs[s], st_offs[s + 1]):
        j = st_list[q]
        if x[X_AGENT, j] < 0:
            continue
        ij, rj = x[X_INP, j], x[X_READY, j]
        if (ij < inp or (ij == inp and j < m)) and rj > free:
            free = rj
    return (free if free > inp else inp) + ti[T_TP, m]


@inline
def _descendant_key(m: int, x: np.ndarray, key: np.ndarray, ti: np.ndarray) -> float:
    d = ti[T_DOWN, m]
    while d >= 0 and ti[T_PLANNED, d]:
        if x[X_AGENT, d] >= 0:
            return key[d]
        d = ti[T_DOWN, d]
    return POS


@inline
def _between(lo: float, hi: float) -> float:
    if lo == NEG and hi == POS:
        return 0.0
    if lo == NEG:
        return hi - 1.0
    if hi == POS:
        return lo + 1.0
    return (lo + hi) / 2.0


@jit
def refresh(
    x: np.ndarray, key: np.ndarray, offs: np.ndarray, ti: np.ndarray, e: np.ndarray
) -> None:
    """Reset the estimates to the evaluator's times ``e`` (LNSState.refresh)."""
    n1 = ti.shape[1] + 1
    copy1(x[X_READY], e[E_READY])
    copy1(x[X_DELIV], e[E_DELIV])
    copy1(x[X_QAFTER], e[E_QAFTER])
    flat = x[X_FLAT]
    for k in range(offs.shape[0] - 1):
        for pos in range(offs[k + 1] - offs[k]):
            m = flat[offs[k] + pos]
            x[X_AGENT, m] = k
            key[m] = x[X_DELIV, m] + pos / n1
    for i in range(offs[offs.shape[0] - 1]):
        m = flat[i]
        x[X_INP, m] = input_of(m, x, ti)


# --------------------------------------------------------------------------- destroy / repair
@jit
def critical_agent(x: np.ndarray, offs: np.ndarray) -> int:
    """The AGV whose last delivery is latest (first on ties; AGV 0 if all are idle)."""
    best, kk = NEG, 0
    for k in range(offs.shape[0] - 1):
        e = x[X_DELIV, x[X_FLAT, offs[k + 1] - 1]] if offs[k + 1] > offs[k] else NEG
        if e > best:
            best, kk = e, k
    return kk


@jit
def destroy(
    pool_lo: int,
    pool_hi: int,
    size: int,
    u: np.ndarray,
    mu_pow: np.ndarray,
    x: np.ndarray,
    offs: np.ndarray,
    ti: np.ndarray,
    ag: np.ndarray,
    dist: np.ndarray,
    via: np.ndarray,
    rows0: np.ndarray,
    vrows0: np.ndarray,
) -> np.ndarray:
    """Remove ``size`` tasks of ``flat[pool_lo:pool_hi]`` by the mu-biased sample (lns.
    _biased_sample with the uniforms ``u``) and re-time their AGVs; returns the victims in
    the reference order (largest ``log(u) / mu ** bias`` first, earlier on ties)."""
    flat = x[X_FLAT]
    n_pool = pool_hi - pool_lo
    keys = np.empty(n_pool)
    for i in range(n_pool):
        v = u[i] if u[i] > 0 else 1e-300
        keys[i] = math.log(v) / mu_pow[flat[pool_lo + i]]
    victims = np.empty(size, dtype=np.int64)
    taken = np.zeros(n_pool, dtype=np.bool_)
    for s in range(size):
        bi = -1
        for i in range(n_pool):
            if not taken[i] and (bi < 0 or keys[i] > keys[bi]):
                bi = i
        taken[bi] = True
        victims[s] = flat[pool_lo + bi]
    n_agents = offs.shape[0] - 1
    first = np.full(n_agents, -1, dtype=np.int64)
    order = np.empty(size, dtype=np.int64)  # AGVs in order of first appearance
    n_order = 0
    for s in range(size):
        m = victims[s]
        k = x[X_AGENT, m]
        pos = -1
        for q in range(offs[k], offs[k + 1]):
            if flat[q] == m:
                pos = q - offs[k]
                break
        if first[k] < 0:
            order[n_order] = k
            n_order += 1
            first[k] = pos
        elif pos < first[k]:
            first[k] = pos
        x[X_AGENT, m] = -1
    # compact the flat sequences (victims have agent -1 now)
    w = 0
    new_offs = offs.copy()
    for k in range(n_agents):
        new_offs[k] = w
        for q in range(offs[k], offs[k + 1]):
            m = flat[q]
            if x[X_AGENT, m] >= 0:
                flat[w] = m
                w += 1
    new_offs[n_agents] = w
    copy1(offs, new_offs)
    for o in range(n_order):
        k = order[o]
        retime(k, first[k], x, offs, ti, ag, dist, via, rows0, vrows0)
    return victims


@jit
def repair(
    order: np.ndarray,
    penalty: float,
    x: np.ndarray,
    key: np.ndarray,
    offs: np.ndarray,
    ti: np.ndarray,
    ag: np.ndarray,
    dist: np.ndarray,
    via: np.ndarray,
    rows0: np.ndarray,
    vrows0: np.ndarray,
    st_offs: np.ndarray,
    st_list: np.ndarray,
) -> None:
    """Insert the tasks of ``order`` one by one, each at its best deadlock-safe position
    by the relaxed estimate (lns._estimated_position, then lns._place)."""
    for o in range(order.shape[0]):
        m = order[o]
        k, i, inp, ready_m = _best_position(m, penalty, x, key, offs, ti, ag, dist, via,
                                            rows0, vrows0, st_offs, st_list)  # fmt: skip
        _place(m, k, i, inp, ready_m, x, key, offs, ti, ag, dist, via, rows0, vrows0)


@inline
def _best_position(
    m: int,
    penalty: float,
    x: np.ndarray,
    key: np.ndarray,
    offs: np.ndarray,
    ti: np.ndarray,
    ag: np.ndarray,
    dist: np.ndarray,
    via: np.ndarray,
    rows0: np.ndarray,
    vrows0: np.ndarray,
    st_offs: np.ndarray,
    st_list: np.ndarray,
) -> tuple[int, int, int, int]:
    """``(agent, position, input, ready estimate)`` of m's best deadlock-safe position."""
    flat, deliv = x[X_FLAT], x[X_DELIV]
    n_agents = offs.shape[0] - 1
    u = ti[T_UP, m]
    k_u = key[u] if u >= 0 and x[X_AGENT, u] >= 0 else NEG
    k_d = _descendant_key(m, x, key, ti)
    inp = input_of(m, x, ti)
    ready_m = _fcfs_ready(m, inp, x, ti, st_offs, st_list)
    top, first, second = 0, 0, 0
    for k in range(n_agents):
        e = deliv[flat[offs[k + 1] - 1]] if offs[k + 1] > offs[k] else 0
        if e > first:
            top, first, second = k, e, first
        elif e > second:
            second = e
    leg_m = ti[T_LEG, m]
    lead = ready_m + leg_m
    have, b0, b1, bk, bi = False, 0.0, 0.0, -1, -1
    for k in range(n_agents):
        base, length = offs[k], offs[k + 1] - offs[k]
        others = second if k == top else first
        old_end = deliv[flat[base + length - 1]] if length else 0
        floor = others if others > old_end else old_end
        prev_key = NEG
        for i in range(length + 1):
            if have:
                t_prev = deliv[flat[base + i - 1]] if i else ag[A_T0, k]
                lb = (t_prev + leg_m) if t_prev > ready_m else lead
                c = lb if lb > floor else floor
                if c > b0 or (c == b0 and lb >= b1):
                    break
            lo = prev_key if prev_key > k_u else k_u
            nxt_key = key[flat[base + i]] if i < length else POS
            hi = nxt_key if nxt_key < k_d else k_d
            prev_key = nxt_key
            if lo >= hi:
                if hi == k_d:
                    break  # lo only grows along the sequence: no later position is safe
                continue
            found, cost, tie = _try_insert(k, i, m, ready_m, others, penalty, have, b0, b1, x,
                                           offs, ti, ag, dist, via, rows0, vrows0)  # fmt: skip
            if found and (not have or cost < b0 or (cost == b0 and tie < b1)):
                have, b0, b1, bk, bi = True, cost, tie, k, i
    return bk, bi, inp, ready_m


@inline
def _place(
    m: int,
    k: int,
    i: int,
    inp: int,
    ready_m: int,
    x: np.ndarray,
    key: np.ndarray,
    offs: np.ndarray,
    ti: np.ndarray,
    ag: np.ndarray,
    dist: np.ndarray,
    via: np.ndarray,
    rows0: np.ndarray,
    vrows0: np.ndarray,
) -> None:
    """Insert m before position i of AGV k, give it a key in between, re-time (lns._place)."""
    flat = x[X_FLAT]
    u = ti[T_UP, m]
    k_u = key[u] if u >= 0 and x[X_AGENT, u] >= 0 else NEG
    k_d = _descendant_key(m, x, key, ti)
    base, length = offs[k], offs[k + 1] - offs[k]
    a = key[flat[base + i - 1]] if i > 0 else NEG
    lo = a if a >= k_u else k_u
    b = key[flat[base + i]] if i < length else POS
    hi = b if b <= k_d else k_d
    key[m] = _between(lo, hi)
    n_agents = offs.shape[0] - 1
    for q in range(offs[n_agents], base + i, -1):
        flat[q] = flat[q - 1]
    flat[base + i] = m
    for kk in range(k + 1, n_agents + 1):
        offs[kk] += 1
    x[X_AGENT, m] = k
    x[X_READY, m] = ready_m
    x[X_INP, m] = inp
    retime(k, i, x, offs, ti, ag, dist, via, rows0, vrows0)


# --------------------------------------------------------------------------- one move, the loop
@jit
def move(
    rng: np.random.Generator,
    share: float,
    destroy_size: int,
    penalty: float,
    cur_x: np.ndarray,
    cur_key: np.ndarray,
    cur_offs: np.ndarray,
    x: np.ndarray,
    key: np.ndarray,
    offs: np.ndarray,
    ti: np.ndarray,
    ag: np.ndarray,
    dist: np.ndarray,
    via: np.ndarray,
    rows0: np.ndarray,
    vrows0: np.ndarray,
    free0: np.ndarray,
    st_offs: np.ndarray,
    st_list: np.ndarray,
    mu_pow: np.ndarray,
    e: np.ndarray,
) -> tuple[float, bool, int]:
    """Candidate ``(x, key, offs)`` = the current plan after one destroy/repair move, and its
    ``(W, feasible, makespan)``; the draws are the reference's (sa._Moves), in its order."""
    copy2(x, cur_x)
    copy1(key, cur_key)
    copy1(offs, cur_offs)
    if share > 0 and rng.random() < share:
        k = critical_agent(x, offs)
        lo, hi = offs[k], offs[k + 1]
    else:
        lo, hi = 0, offs[offs.shape[0] - 1]
    if hi > lo:
        size = integer(rng, 1, min(destroy_size, hi - lo) + 1)
        u = np.empty(hi - lo)
        for i in range(hi - lo):  # rng.random(n): n draws of one double
            u[i] = rng.random()
        victims = destroy(lo, hi, size, u, mu_pow, x, offs, ti, ag, dist, via, rows0, vrows0)
    else:
        victims = np.empty(0, dtype=np.int64)
    perm = permutation(rng, victims.shape[0])
    order = np.empty_like(victims)  # victims[perm], without fancy indexing's compile
    for i in range(perm.shape[0]):
        order[i] = victims[perm[i]]
    for i in range(1, order.shape[0]):  # stable insertion sort by mu
        m = order[i]
        j = i - 1
        while j >= 0 and ti[T_MU, order[j]] > ti[T_MU, m]:
            order[j + 1] = order[j]
            j -= 1
        order[j + 1] = m
    repair(order, penalty, x, key, offs, ti, ag, dist, via, rows0, vrows0, st_offs, st_list)
    makespan, n_stock, n_tardy, excess, deadlock = evaluate_fcfs(
        x[X_FLAT], offs, ti, ag, dist, via, rows0, vrows0, free0, e
    )
    if deadlock:
        return POS, False, makespan
    if n_stock == 0 and n_tardy == 0:
        return float(makespan), True, makespan
    return makespan + penalty * excess + 100.0 * penalty * n_stock, False, makespan


# loop state (float64 vector passed in and out of anneal)
L_W, L_TEMP, L_IT, L_SCHED, L_BEST_BAD, L_BEST_W, L_ACC, L_IMP = 0, 1, 2, 3, 4, 5, 6, 7
N_L = 8
# loop settings (float64 vector)
S_ALPHA, S_T0, S_TEND, S_STEPS, S_SCHEDULES, S_MAXIT, S_SHARE, S_DSIZE, S_PENALTY = range(9)
N_S = 9


@jit
def anneal(
    rng: np.random.Generator,
    chunk: int,
    ls: np.ndarray,
    cfg: np.ndarray,
    hist_cur: np.ndarray,
    hist_best: np.ndarray,
    cur_x: np.ndarray,
    cur_key: np.ndarray,
    cur_offs: np.ndarray,
    x: np.ndarray,
    key: np.ndarray,
    offs: np.ndarray,
    best_x: np.ndarray,
    best_key: np.ndarray,
    best_offs: np.ndarray,
    ti: np.ndarray,
    ag: np.ndarray,
    dist: np.ndarray,
    via: np.ndarray,
    rows0: np.ndarray,
    vrows0: np.ndarray,
    free0: np.ndarray,
    st_offs: np.ndarray,
    st_list: np.ndarray,
    mu_pow: np.ndarray,
    e: np.ndarray,
) -> tuple[int, bool]:
    """Up to ``chunk`` iterations of the annealing loop of :func:`heuristics.sa.solve_sa`
    (Metropolis acceptance, temperature / iteration stop, reheats from the best plan).

    ``ls`` carries the loop state between calls; the caller checks the time between them.
    Returns ``(iterations done, finished)``.
    """
    steps, n_sched, max_it = int(cfg[S_STEPS]), int(cfg[S_SCHEDULES]), int(cfg[S_MAXIT])
    share, dsize, penalty = cfg[S_SHARE], int(cfg[S_DSIZE]), cfg[S_PENALTY]
    w, temp, it, sched = ls[L_W], ls[L_TEMP], int(ls[L_IT]), int(ls[L_SCHED])
    done, finished = 0, False
    while done < chunk:
        if max_it >= 0 and it >= max_it:
            finished = True
            break
        if temp <= cfg[S_TEND]:
            if sched >= n_sched:
                finished = True
                break
            copy2(cur_x, best_x)  # reheat: the next schedule starts from the best plan
            copy1(cur_key, best_key)
            copy1(cur_offs, best_offs)
            w, temp, sched = ls[L_BEST_W], cfg[S_T0], sched + 1
        w_new, feasible, _ = move(rng, share, dsize, penalty, cur_x, cur_key, cur_offs, x, key,
                                  offs, ti, ag, dist, via, rows0, vrows0, free0, st_offs,
                                  st_list, mu_pow, e)  # fmt: skip
        delta = w_new - w
        if delta < 0:
            ok = True
        elif np.isinf(delta) or temp <= 0:
            ok = False
        else:
            ok = rng.random() < math.exp(-delta / temp)
        if ok:
            refresh(x, key, offs, ti, e)
            copy2(cur_x, x)
            copy1(cur_key, key)
            copy1(cur_offs, offs)
            w = w_new
            ls[L_ACC] += 1
            bad = 0.0 if feasible else 1.0
            if bad < ls[L_BEST_BAD] or (bad == ls[L_BEST_BAD] and w_new < ls[L_BEST_W]):
                ls[L_BEST_BAD], ls[L_BEST_W] = bad, w_new
                copy2(best_x, x)
                copy1(best_key, key)
                copy1(best_offs, offs)
                ls[L_IMP] += 1
        hist_cur[done] = w
        hist_best[done] = ls[L_BEST_W]
        done += 1
        it += 1
        if it % steps == 0:
            temp *= cfg[S_ALPHA]
    ls[L_W], ls[L_TEMP], ls[L_IT], ls[L_SCHED] = w, temp, it, sched
    return done, finished
