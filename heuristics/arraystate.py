"""Array-based SA/LNS engine: the search state in numpy arrays, moves in compiled kernels.

It runs the paper's move (mu-biased destroy, anywhere or on the critical AGV, then best
insertion by the relaxed estimate) and the evaluator pass in the heuristic plan space
(stations first-come-first-served, resupply by need: what the simulator executes). The
reference path (:class:`heuristics.lns.LNSState` with :func:`instances.evaluate.evaluate_times`)
does the same arithmetic on Python lists; for one seed both give the same plan, because the
random draws are made here, from the caller's generator, in the reference order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from heuristics import kernels as kn
from heuristics.lns import fixed_inputs
from instances.evaluate import EvalState, origin_rows
from instances.model import Instance
from instances.plan import Plan


def read_only(a: np.ndarray) -> np.ndarray:
    """A read-only C-contiguous int64 view of ``a`` (a copy only if its layout differs).

    numba compiles one specialization per argument type, and read-only is part of the type:
    ``inst.dist`` is read-only while ``via_resupply`` is writable without resupply points, so
    passing them as they come compiled every kernel twice or three times on a cold cache
    (about 13 s of CPU each time). One flag for every instance: one compile."""
    out = np.ascontiguousarray(a, dtype=np.int64).view()
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class Problem:
    """The constant arrays of one planning problem (instance, start state, task set)."""

    ti: np.ndarray
    ag: np.ndarray
    dist: np.ndarray
    via: np.ndarray
    rows0: np.ndarray
    vrows0: np.ndarray
    free0: np.ndarray
    st_offs: np.ndarray
    st_list: np.ndarray
    mu_pow: np.ndarray

    @classmethod
    def of(
        cls, inst: Instance, state: EvalState | None, tasks: list[int], removal_bias: float
    ) -> Problem:
        a, n = inst.arrays, inst.n_tasks
        ti = np.zeros((kn.N_T, n), dtype=np.int64)
        ti[kn.T_PICK], ti[kn.T_DELIV], ti[kn.T_TP] = a.pickup, a.delivery, a.t_p
        ti[kn.T_DPLUS], ti[kn.T_DMINUS] = a.d_plus, a.d_minus
        ti[kn.T_UP], ti[kn.T_DOWN], ti[kn.T_MU] = a.upstream, a.downstream, a.mu
        ti[kn.T_LIMIT] = np.add(a.deadline, a.tau)
        ti[kn.T_LEG] = inst.dist[a.pickup, a.delivery]
        ti[kn.T_PLANNED, tasks] = 1
        for m, t in fixed_inputs(inst, ti[kn.T_PLANNED], state).items():
            ti[kn.T_FIXED, m], ti[kn.T_HASFIX, m] = t, 1
        ag = np.zeros((kn.N_A, inst.n_agents), dtype=np.int64)
        if state is not None:
            ag[kn.A_T0], ag[kn.A_Q0] = state.agent_time, state.agent_stock
        else:
            ag[kn.A_Q0] = [g.stock for g in inst.agents]
        ag[kn.A_CAP] = [g.capacity for g in inst.agents]
        ag[kn.A_RESUPPLY] = int(inst.n_resupply > 0)
        rows, vrows, _ = origin_rows(inst, state)
        pick = np.asarray(a.pickup)[tasks]
        st_list = np.asarray(tasks, dtype=np.int64)[np.argsort(pick, kind="stable")]
        counts = np.bincount(pick, minlength=inst.n_stations)
        free0 = np.zeros(inst.n_stations, dtype=np.int64)
        if state is not None:
            free0[:] = state.station_free
        return cls(
            ti=np.asfortranarray(ti),  # task-major: one task's constants share a cache line
            ag=ag,
            dist=read_only(inst.dist),
            via=read_only(inst.via_resupply[0]),
            rows0=np.asarray(rows, dtype=np.int64),
            vrows0=np.asarray(vrows, dtype=np.int64),
            free0=free0,
            st_offs=np.concatenate([[0], np.cumsum(counts)]).astype(np.int64),
            st_list=st_list,
            # Python's ** per task, as the reference's ``mu[m] ** bias``
            mu_pow=np.array([float(mu) ** removal_bias for mu in a.mu]),
        )


@dataclass
class ArrayState:
    """A plan and its estimates: ``x`` (rows ``kernels.X_*``), keys, sequence offsets."""

    x: np.ndarray
    key: np.ndarray
    offs: np.ndarray

    @classmethod
    def empty(cls, n_tasks: int, n_agents: int) -> ArrayState:
        x = np.zeros((kn.N_X, n_tasks), dtype=np.int64)
        x[kn.X_AGENT] = -1
        return cls(x, np.full(n_tasks, kn.NEG), np.zeros(n_agents + 1, dtype=np.int64))

    def load(self, sequences: tuple[tuple[int, ...], ...]) -> None:
        flat = [m for s in sequences for m in s]
        self.x[kn.X_FLAT, : len(flat)] = flat
        self.offs[1:] = np.cumsum([len(s) for s in sequences])

    def copy_from(self, other: ArrayState) -> None:
        np.copyto(self.x, other.x)
        np.copyto(self.key, other.key)
        np.copyto(self.offs, other.offs)

    def sequences(self) -> tuple[tuple[int, ...], ...]:
        flat, o = self.x[kn.X_FLAT].tolist(), self.offs.tolist()
        return tuple(tuple(flat[o[k] : o[k + 1]]) for k in range(len(o) - 1))


@dataclass(frozen=True, slots=True)
class Scored:
    """The evaluator's verdict on the candidate: W and feasibility."""

    w: float
    feasible: bool
    makespan: int


class ArrayEngine:
    """The search's current, candidate and best plans in arrays (see the module docstring).

    ``propose`` builds a candidate from the current plan with one move and scores it;
    ``accept`` makes it current; ``keep_best`` / ``restart_from_best`` manage the best plan.
    """

    def __init__(
        self,
        inst: Instance,
        state: EvalState | None,
        tasks: list[int],
        sequences: tuple[tuple[int, ...], ...],
        *,
        penalty: float,
        destroy_size: int,
        removal_bias: float,
        critical_share: float,
    ) -> None:
        self.p = Problem.of(inst, state, tasks, removal_bias)
        self.penalty, self.destroy_size, self.share = penalty, destroy_size, critical_share
        n, k = inst.n_tasks, inst.n_agents
        self.mu = self.p.ti[kn.T_MU]
        self.e = np.zeros((kn.N_E, n), dtype=np.int64, order="F")
        self.cur, self.cand, self.best = (ArrayState.empty(n, k) for _ in range(3))
        self.cur.load(sequences)
        self.evaluate(self.cur)
        kn.refresh(self.cur.x, self.cur.key, self.cur.offs, self.p.ti, self.e)
        self.best.copy_from(self.cur)

    def _static(self) -> tuple[np.ndarray, ...]:
        p = self.p
        return (p.ti, p.ag, p.dist, p.via, p.rows0, p.vrows0, p.free0, p.st_offs, p.st_list,
                p.mu_pow, self.e)  # fmt: skip

    def evaluate(self, st: ArrayState) -> Scored:
        p = self.p
        makespan, n_stock, n_tardy, excess, deadlock = kn.evaluate_fcfs(
            st.x[kn.X_FLAT], st.offs, p.ti, p.ag, p.dist, p.via, p.rows0, p.vrows0, p.free0, self.e
        )
        if deadlock:
            return Scored(float("inf"), False, makespan)
        if n_stock == 0 and n_tardy == 0:
            return Scored(float(makespan), True, makespan)
        # the reference's penalised(), term by term (same float rounding)
        w = makespan + self.penalty * excess + 100.0 * self.penalty * n_stock
        return Scored(w, False, makespan)

    def propose(self, rng: np.random.Generator) -> Scored:
        cur, c = self.cur, self.cand
        w, feasible, makespan = kn.move(
            rng, self.share, self.destroy_size, self.penalty, cur.x, cur.key, cur.offs,
            c.x, c.key, c.offs, *self._static(),
        )  # fmt: skip
        return Scored(w, feasible, makespan)

    def anneal(
        self, rng: np.random.Generator, loop: np.ndarray, cfg: np.ndarray, chunk: int
    ) -> tuple[list[float], list[float], bool]:
        """``chunk`` iterations of the compiled loop (kernels.anneal): histories, finished."""
        cur, c, b = self.cur, self.cand, self.best
        hist_cur, hist_best = np.empty(chunk), np.empty(chunk)
        done, finished = kn.anneal(
            rng, chunk, loop, cfg, hist_cur, hist_best, cur.x, cur.key, cur.offs,
            c.x, c.key, c.offs, b.x, b.key, b.offs, *self._static(),
        )  # fmt: skip
        return hist_cur[:done].tolist(), hist_best[:done].tolist(), bool(finished)

    def accept(self) -> None:
        """The last candidate becomes the current plan, its estimates reset to its true times."""
        c = self.cand
        kn.refresh(c.x, c.key, c.offs, self.p.ti, self.e)
        self.cur, self.cand = c, self.cur

    def complete(self, order: list[int]) -> tuple[tuple[int, ...], ...]:
        """Insert the unplaced tasks ``order`` into the current (partial) plan, in that order,
        each at its best position by the repair's estimate; the completed sequences."""
        p, c = self.p, self.cur
        kn.repair(
            np.asarray(order, dtype=np.int64), self.penalty, c.x, c.key, c.offs, p.ti, p.ag,
            p.dist, p.via, p.rows0, p.vrows0, p.st_offs, p.st_list,
        )  # fmt: skip
        return c.sequences()

    def keep_best(self) -> None:
        self.best.copy_from(self.cur)

    def restart_from_best(self) -> None:
        self.cur.copy_from(self.best)

    def best_plan(self) -> Plan:
        return Plan(self.best.sequences())
