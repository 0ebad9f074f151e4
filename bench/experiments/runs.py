"""Run kinds: one function per kind, ``fn(config, seed) -> flat metrics dict``.

A config is a plain JSON-able dict (it is hashed into the run's key, see
:func:`bench.experiments.keys.run_key`); the result is a flat dict of JSON scalars. Every run
is a pure function of its config and seed: all randomness comes from ``seed`` (instance
generation when the instance spec has no seed of its own, SA's ``numpy.random.Generator``, the
simulator's seed, Monte Carlo draws), so the worker count or the machine does not change a result.
Metrics whose name ends in ``_s`` are wall/CPU timings and are the only ones that may differ
between two executions of the same run.

Instance specs (``config["instance"]``):

- ``{"file": "instances/sets/small/x.json", "sha256": "..."}``: a shipped file (the hash,
  filled in by the sweep planner, makes a changed file a different run);
- ``{"preset": "paper", "agents": 60, ...generator overrides}``: generated in memory with
  ``seed`` = the spec's ``seed`` if present, else the run's seed.

Heavy modules (solvers, simulator, channel) are imported inside the run functions so that a
worker only pays for what it runs, and a module that is missing fails only its runs.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from bench.compose import simulate
from bench.experiments.canonical import sim_config

# ROOT, file_sha256 and resolve_path lived here until issue 26: re-exported for old importers
from bench.experiments.cases import ROOT as ROOT
from bench.experiments.cases import file_sha256 as file_sha256
from bench.experiments.cases import load_case
from bench.experiments.cases import resolve_path as resolve_path

# excess lived here until issue 26 (the report reads it without importing the run kinds)
from bench.experiments.gap_sweep import excess as excess
from bench.experiments.kinds import KIND_NAMES
from bench.registry import method as registered
from instances.errors import InputError
from instances.evaluate import estimated_makespan
from instances.greedy import solve_greedy
from instances.model import Instance
from instances.plan import Plan
from instances.validate import validate_schedule
from sim.channel import montecarlo, p_success, throughput
from sim.channel_config import channel_from_flat

Metrics = dict[str, Any]
RunFn = Callable[[dict[str, Any], int], Metrics]


def _scalars(d: dict[str, Any], prefix: str = "") -> Metrics:
    """Keep JSON scalars only, numpy scalars unwrapped, names prefixed."""
    out: Metrics = {}
    for k, v in d.items():
        if hasattr(v, "item"):
            v = v.item()
        if v is None or isinstance(v, bool | int | float | str):
            out[prefix + k] = v
    return out


# ---------------------------------------------------------------------- cheap kinds
def greedy_run(config: dict[str, Any], seed: int) -> Metrics:
    """Greedy plan on one instance: estimated makespan (a cheap kind for smoke tests)."""
    inst = load_case(config["instance"], seed)
    res = solve_greedy(inst)
    return {
        "makespan": res.makespan,
        "feasible": res.is_feasible(),
        "n_agents": inst.n_agents,
        "n_tasks": inst.n_tasks,
        "runtime_s": res.runtime_s,
    }


def evaluate_run(config: dict[str, Any], seed: int) -> Metrics:
    """Estimated makespan of a random feasible-by-construction plan (seeded shuffle of greedy).

    Tasks are dealt round-robin in (release, mu, id) order after a seeded permutation of the
    AGVs, so the plan respects precedence and never deadlocks.
    """
    inst = load_case(config["instance"], seed)
    rng = np.random.default_rng(seed)
    order = sorted(range(inst.n_tasks), key=lambda m: (inst.release[m], inst.tasks[m].mu, m))
    agents = rng.permutation(inst.n_agents)
    seqs: list[list[int]] = [[] for _ in range(inst.n_agents)]
    for i, m in enumerate(order):
        seqs[int(agents[i % inst.n_agents])].append(m)
    t0 = time.perf_counter()
    makespan, feasible = estimated_makespan(inst, Plan.of(seqs))
    return {"makespan": makespan, "feasible": feasible, "eval_s": time.perf_counter() - t0}


# ---------------------------------------------------------------------- solve
def solve_run(config: dict[str, Any], seed: int) -> Metrics:
    """One registered method (a built-in or a plugin) solved offline on one instance:
    ``config = {"instance": spec, "method": name, "params": {...its parameter model...}}``.
    Metrics: ``makespan``, ``status``, ``bound``, ``gap`` (the solver's), ``valid``,
    ``time_s``, the instance's size and the method's scalar statistics (``stat_<name>``)."""
    inst = load_case(config["instance"], seed)
    m = registered(config["method"], "method")
    cpu = time.process_time()
    res = m.run(inst, config.get("params", {}), np.random.default_rng(seed))
    cpu_s = time.process_time() - cpu
    return {
        "n_agents": inst.n_agents,
        "n_tasks": inst.n_tasks,
        "makespan": res.makespan,
        "status": res.status,
        "bound": res.bound,
        "gap": res.gap,
        "valid": _valid(inst, res),
        "time_s": res.runtime_s,
        "cpu_s": cpu_s,  # of this process: other jobs on the machine do not inflate it
        **_scalars(res.stats.as_dict(), "stat_"),
    }


def replay_run(config: dict[str, Any], seed: int) -> Metrics:
    """A registered method's plan replayed by the simulator: ``config = {"instance": spec,
    "method": name, "params": {...}, "sim": SimConfig settings, "schemes": [...]}``; the
    method solves once, then one episode per scheme executes its plan (online assignment
    when it found none). Metrics: the solve's ``status``, ``makespan``, ``bound`` and
    ``time_s``, and ``<scheme>_makespan``, ``<scheme>_failed`` of each episode."""
    inst = load_case(config["instance"], seed)
    res = registered(config["method"], "method").run(
        inst, config.get("params", {}), np.random.default_rng(seed)
    )
    out: Metrics = {"n_agents": inst.n_agents, "n_tasks": inst.n_tasks, "status": res.status}
    out.update(makespan=res.makespan, bound=res.bound, time_s=res.runtime_s)
    for scheme in config["schemes"]:
        ep = _episode(inst, {**config["sim"], "scheme": scheme}, seed, plan=res.plan)
        out[f"{scheme}_makespan"] = ep["makespan"]
        out[f"{scheme}_failed"] = ep.get("failed")
    return out


# ---------------------------------------------------------------------- gap
def _valid(inst: Instance, res: Any) -> bool | None:
    """Whether the result's schedule passes the independent validator (None: no schedule)."""
    if res.schedule is None:
        return None

    return not validate_schedule(inst, res.schedule)


def _exact(inst: Instance, method: str, opts: dict[str, Any], seed: int) -> tuple[Metrics, Any]:
    """The exact ``method`` (cpsat or milp, through the method registry) with the exact
    model's parameters ``opts`` and no SA/LNS start: the model alone, which draws nothing
    from the run's stream."""
    rng = np.random.default_rng(seed)
    res = registered(method, "method").run(inst, {**opts, "sa_start": False}, rng)
    m = {
        f"{method}_status": res.status,
        f"{method}_makespan": res.makespan,
        f"{method}_bound": res.bound,
        f"{method}_gap": res.gap,
        f"{method}_time_s": res.runtime_s,
        f"{method}_valid": _valid(inst, res),
    }
    return m, res


def gap_run(config: dict[str, Any], seed: int) -> Metrics:
    """One instance of the gap tables, by ``config["stage"]``:

    - ``exact`` (seed-independent): CP-SAT and MILP status, makespan, bound, solve time;
    - ``heuristic`` (per seed): each method of ``config["methods"]`` (name -> parameters;
      built-ins or plugins) and its gap to the optimum W* (:func:`optimum`: the proven
      reference ``config["reference"]``, else a proof by this run's CP-SAT, else none), and
      to the reference's best and bound (``<name>_gap_best``, ``<name>_gap_bound``: the
      interval an unproven instance shows), :func:`excess`; then the simulated makespans
      (:func:`_simulated`);
    - ``reference`` (per seed): each method against the set's reference entry
      ``config["reference"]``: ``<name>_gap_best`` = excess over ``best_makespan`` and
      ``<name>_gap_bound`` = excess over ``lower_bound``; with the entry's numbers and its
      own gap ``ref_gap`` = (best - bound) / best.
    """
    inst = load_case(config["instance"], seed)
    out: Metrics = {"n_agents": inst.n_agents, "n_tasks": inst.n_tasks}
    stage = config["stage"]
    if stage == "exact":
        return {**out, **_exact_stage(inst, config, seed)}
    if stage == "reference":
        ref = config["reference"]
        best, bound = ref["best_makespan"], ref["lower_bound"]
        out.update(
            best_makespan=best,
            lower_bound=bound,
            ref_optimal=ref["status"] == "optimal",
            ref_gap=(best - bound) / best if best else None,
        )
        refs = {"gap_best": best, "gap_bound": bound}
        for name, values in config["methods"].items():
            out.update(_method_metrics(inst, name, values, seed, refs))
        return out
    _, exact = _exact(inst, "cpsat", config["cpsat"], seed)
    opt, source = optimum(config.get("reference"), exact)
    out.update({"opt_makespan": opt, "opt_source": source, "opt_status": exact.status})
    out["opt_bound"] = exact.bound
    gaps: dict[str, int | None] = {"gap": opt}
    if "reference" in config:
        ref = config["reference"]
        out.update(ref_best=ref["best_makespan"], ref_bound=ref["lower_bound"])
        gaps.update(gap_best=ref["best_makespan"], gap_bound=ref["lower_bound"])
    for name, values in config["methods"].items():
        out.update(_method_metrics(inst, name, values, seed, gaps))
    return {**out, **_simulated(inst, config, seed, exact, opt)}


def optimum(ref: dict[str, Any] | None, exact: Any) -> tuple[int | None, str]:
    """W* and where it comes from: the reference entry when it is proven optimal, else the
    CP-SAT run when it proves it, else none (an unproven value is never taken for W*)."""
    if ref is not None and ref["status"] == "optimal":
        if exact.status == "optimal" and exact.makespan != ref["best_makespan"]:
            raise RuntimeError(  # two proofs that disagree: a bug, never hidden
                f"proven optimum {exact.makespan} != the reference's {ref['best_makespan']}"
            )
        return int(ref["best_makespan"]), "references"
    if exact.status == "optimal" and exact.makespan is not None:
        return int(exact.makespan), "cpsat"
    return None, "unproven"


def _exact_stage(inst: Instance, config: dict[str, Any], seed: int) -> Metrics:
    out: Metrics = {}
    for method in ("cpsat", "milp"):
        if method in config:
            out.update(_exact(inst, method, config[method], seed)[0])
    if "cpsat_makespan" in out and "milp_makespan" in out:
        out["exact_agree"] = out["cpsat_makespan"] == out["milp_makespan"]
    return out


def _simulated(
    inst: Instance, config: dict[str, Any], seed: int, exact: Any, opt: int | None
) -> Metrics:
    """Simulated makespans of SA + A* under each scheme of ``config["schemes"]``, and of the
    CP-SAT plan replayed under ``comm`` (ideal): ``sim_<scheme>_makespan`` and
    ``sim_comm_exact_makespan``, each with its gap to W*."""
    out: Metrics = {}
    runs = [(s, s, None) for s in config.get("schemes", ())]
    if config.get("replay_exact") and exact.plan is not None:
        runs.append(("comm_exact", "comm", exact.plan))
    for label, scheme, plan in runs:
        ep = _episode(inst, {**config["sim"], "scheme": scheme}, seed, plan=plan)
        out[f"sim_{label}_makespan"] = ep["makespan"]
        out[f"sim_{label}_gap"] = excess(ep["makespan"], opt)
        out[f"sim_{label}_failed"] = ep.get("failed")
    return out


def _method_metrics(
    inst: Instance, name: str, values: dict[str, Any], seed: int, refs: dict[str, int | None]
) -> Metrics:
    """A registered method (or plugin) solved offline: ``<name>_makespan``, its excess over
    each reference (``<name>_<suffix>`` for each ``suffix: reference`` of ``refs``),
    ``<name>_valid``, ``<name>_time_s`` (and iterations if the method counts them)."""
    res = registered(name, "methods").run(inst, values, np.random.default_rng(seed))
    out: Metrics = {f"{name}_makespan": res.makespan}
    out.update({f"{name}_{suffix}": excess(res.makespan, ref) for suffix, ref in refs.items()})
    out.update({f"{name}_time_s": res.runtime_s, f"{name}_valid": _valid(inst, res)})
    if res.stats.iterations is not None:
        out[f"{name}_iterations"] = res.stats.iterations
    return out


# ---------------------------------------------------------------------- episodes
def _episode(inst: Instance, sim: dict[str, Any], seed: int, plan: Any = None) -> Metrics:
    res = simulate(inst, sim_config(sim), seed, plan=plan)
    return _scalars(dict(res.metrics))


def episode_run(config: dict[str, Any], seed: int) -> Metrics:
    """One simulator episode: ``config = {"instance": spec, "sim": SimConfig settings}`` (in
    the compact form of :mod:`bench.experiments.canonical`; ``sim["channel"]`` a table
    ``{"C", "S", "D"[, "sigma"]}``). The metrics are the episode's (``makespan``, ...).
    """
    inst = load_case(config["instance"], seed)
    return {"n_agents": inst.n_agents, **_episode(inst, config["sim"], seed)}


# ---------------------------------------------------------------------- channel
def channel_run(config: dict[str, Any], seed: int) -> Metrics:
    """Closed-form and (if ``mc_slots`` > 0) Monte Carlo uplink success at one point.

    ``config = {"channel": {"C", "S", "D"[, "sigma"]}, "agents": K, "mc_slots": N}``.
    Metrics: ``p_success``, ``throughput`` (closed form, eta = K * P_success), and
    ``mc_p_success``, ``mc_stderr``, ``mc_throughput``.
    """
    cfg = channel_from_flat(dict(config["channel"]))
    k = int(config["agents"])
    out: Metrics = {"p_success": float(p_success(cfg, k)), "throughput": float(throughput(cfg, k))}
    n_slots = int(config.get("mc_slots", 0))
    if n_slots > 0:
        t0 = time.perf_counter()
        p_hat, se = montecarlo(cfg, k, n_slots, np.random.default_rng(seed))
        out.update(
            mc_p_success=float(p_hat),
            mc_stderr=float(se),
            mc_throughput=k * float(p_hat),
            mc_s=time.perf_counter() - t0,
        )
    return out


# ---------------------------------------------------------------------- runner self-test
def probe_run(config: dict[str, Any], seed: int) -> Metrics:
    """Exercise the runner: sleep ``config["sleep"]`` s, then raise if ``config["raise"]``, or
    end the worker process abruptly if ``config["crash"]`` (``os._exit``; pool workers only:
    with ``--workers 1`` it would end the sweep itself). When the environment names a file in
    ``AGVBENCH_PROBE_LOG``, each finished run appends ``offset:seed pid`` to it (how the
    concurrency tests count executions; not part of the run's key), and
    ``AGVBENCH_PROBE_SLEEP`` adds seconds to each run's sleep (a slow sweep beside fast ones;
    not part of the key either)."""
    import os

    time.sleep(float(config.get("sleep", 0.0)) + float(os.environ.get("AGVBENCH_PROBE_SLEEP", 0)))
    if config.get("raise"):
        raise ValueError(f"probe asked to raise (seed {seed})")
    if config.get("crash"):
        os._exit(17)
    offset = int(config.get("offset", 0))
    log = os.environ.get("AGVBENCH_PROBE_LOG")
    if log:
        with open(log, "a") as f:  # one short append: atomic between processes
            f.write(f"{offset}:{seed} {os.getpid()}\n")
    return {"value": seed * 2 + offset}


def reference_run(config: dict[str, Any], seed: int) -> Metrics:
    """One instance of a set's reference file (:mod:`bench.references`)."""
    from bench.reference_run import reference_run as run_reference  # solvers: 2.5 s CPU

    return run_reference(config, seed)


def bound_probe_run(config: dict[str, Any], seed: int) -> Metrics:
    """One unproven reference entry's bound probe (:mod:`bench.experiments.bound_probe`)."""
    from bench.experiments.bound_probe import bound_probe_run as probe  # ortools, scipy: 3 s CPU

    return probe(config, seed)


RUN_KINDS: dict[str, RunFn] = {
    "probe": probe_run,
    "greedy": greedy_run,
    "solve": solve_run,
    "evaluate": evaluate_run,
    "gap": gap_run,
    "episode": episode_run,
    "channel": channel_run,
    "reference": reference_run,
    "replay": replay_run,
    "bound_probe": bound_probe_run,
}
if tuple(RUN_KINDS) != KIND_NAMES:  # the light list that experiment files are checked against
    raise RuntimeError(f"bench.experiments.kinds lists {KIND_NAMES}, not {tuple(RUN_KINDS)}")


def run(kind: str, config: dict[str, Any], seed: int) -> Metrics:
    """Dispatch to the run kind's function."""
    try:
        fn = RUN_KINDS[kind]
    except KeyError:
        raise InputError(
            f"unknown run kind {kind!r}; known: {sorted(RUN_KINDS)}", field="kind"
        ) from None
    return fn(config, seed)
