"""The reference run kind (``reference`` in :data:`bench.experiments.runs.RUN_KINDS`): one
instance of a set solved by SA/LNS then CP-SAT (the registry's ``cpsat``: :mod:`bench.hybrid`),
its entry in the form :func:`bench.references.merge` takes. Apart from
:mod:`bench.references` (the file format), which the report and the sweeps read without
loading the solvers."""

from __future__ import annotations

import json
import math
import time
from typing import Any

import numpy as np

from bench.experiments.cases import ROOT, load_case
from bench.references import plan_path
from bench.registry import method
from heuristics.sa import SAParams, solve_sa
from instances.errors import InputError
from instances.evaluate import evaluate
from instances.io import load_plan, plan_to_dict
from instances.model import Instance
from instances.plan import Plan
from instances.statistics import Statistics


def _bound_method(stats: Statistics, bound: float) -> str:
    """Which argument proved ``bound``: the first a-priori part that reaches it, else the
    relaxation (whose bound includes the a-priori ones, so it is asked last)."""
    for part in ("station", "chain", "route", "work", "relax", "time"):
        if stats.lb_parts.get(part, -math.inf) >= bound:
            names = {"relax": "relaxation", "route": "route-length LP", "time": "time-indexed"}
            return names.get(part, part)
    return "cpsat search"


def budget_of(config: dict[str, Any]) -> dict[str, Any]:
    """The budget of a reference run's config: CP-SAT's work and wall cap, and the SA/LNS
    polish settings when it had one."""
    out: dict[str, Any] = {k: config[k] for k in ("work", "time_limit") if k in config}
    if config.get("polish"):
        out["polish"] = {k: v for k, v in config["polish"].items() if k != "start"}
    return out


def reference_run(config: dict[str, Any], seed: int) -> dict[str, Any]:
    """One instance: SA/LNS then CP-SAT with ``work`` deterministic units (capped at
    ``time_limit`` seconds) on ``threads``; with a ``polish`` config, a longer SA/LNS run
    from the stored best plan first (:func:`_polish`), whose plan is CP-SAT's warm start.
    ``runtime_s`` is the whole run's, the polish included."""
    t0 = time.perf_counter()
    inst = load_case(config["instance"], seed)
    warm, how = None, "SA start"
    if config.get("polish"):
        warm, how = _polish(inst, config["instance"]["file"], config["polish"], seed)
    params: dict[str, Any] = {
        k: config[k] for k in ("time_limit", "threads", "work") if k in config
    }
    # the registry's cpsat: an SA/LNS start (the seed's stream) unless the polish gave one
    rng = np.random.default_rng(seed)
    res = method("cpsat", "method").run(inst, {**params, "warm_start": warm}, rng)
    source = res.stats.incumbent_source or "none"
    out: dict[str, Any] = {
        "instance": inst.name,
        "status": res.status,
        "makespan": res.makespan,
        "bound": None if res.bound is None else int(res.bound),
        "runtime_s": round(time.perf_counter() - t0, 3),
        "threads": config["threads"],
        "budget": budget_of(config),
        "stopped_by": res.stats.stopped_by or "",
        "method": f"cpsat ({how}), plan from {source.replace('warm_start', 'sa')}",
        "bound_method": _bound_method(res.stats, res.bound) if res.bound is not None else "",
        "plan": None,
    }
    if res.plan is not None and res.schedule is not None and res.schedule.feasible:
        out["plan"] = json.dumps(plan_to_dict(res.plan, res.schedule, {"instance": inst.name}))
    return out


def _polish(inst: Instance, rel: str, polish: dict[str, Any], seed: int) -> tuple[Plan, str]:
    """SA/LNS with ``polish`` (steps per level, restarts, seconds) started from the stored best
    plan of the instance (``keep``); the better of its plan and the stored one."""
    path = plan_path((ROOT / rel).parent, inst.name)
    start = load_plan(path, inst) if path.is_file() else None
    params = SAParams(
        time_limit=polish["time_limit"], steps=polish["steps"], restarts=polish["restarts"]
    )
    keep = None if start is None else tuple(tuple(s) for s in start.sequences)
    res = solve_sa(inst, params, np.random.default_rng(seed), keep=keep)
    how = f"SA start: {polish['steps']} moves per level, {polish['restarts']} schedules"
    plans = [p for p in (res.plan if res.is_feasible() else None, start) if p is not None]
    if not plans:
        raise InputError(f"{inst.name}: no feasible start plan to polish", field="polish")
    return min(plans, key=lambda p: evaluate(inst, p).makespan), how
