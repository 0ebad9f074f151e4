"""``simulate(inst, config, seed, plan=None, trace=None)``: one seeded episode, the contract
every sweep and the CLI use. The seed feeds three named streams (:mod:`instances.streams`:
task assigner, reception trace, collision jitter), never shared with an instance's streams,
so the same seed gives identical metrics and the channel depends only on (seed, channel, K).
"""

from __future__ import annotations

import time

import numpy as np

from instances.errors import InputError
from instances.greedy import greedy_plan
from instances.model import Instance
from instances.plan import Plan
from instances.streams import Domain, stream
from sim.channel import parse_channel_spec
from sim.config import SimConfig
from sim.episode import EpisodeResult, build_trace, run_episode
from sim.floor import Grid
from sim.production import FixedPlanAssigner
from sim.protocols import AssignmentRequest, TaskAssigner
from sim.trace import ReceptionTrace, UplinkGate


class GreedyPlanAssigner:
    """Fallback greedy MRTA (instances.greedy) used when heuristics.assigners is absent."""

    def assign(self, inst: Instance, request: AssignmentRequest, rng: np.random.Generator) -> Plan:
        return greedy_plan(inst, tasks=sorted(request.tasks), state=request.state)


def make_assigner(cfg: SimConfig) -> TaskAssigner:
    """The MRTA of ``cfg.mrta``: heuristics.assigners' SA/LNS or greedy."""
    try:
        from heuristics import assigners
    except ImportError:
        assigners = None  # type: ignore[assignment]
    if cfg.mrta == "greedy":
        if assigners is not None and hasattr(assigners, "GreedyAssigner"):
            return assigners.GreedyAssigner()  # type: ignore[no-any-return,unused-ignore]
        return GreedyPlanAssigner()
    if assigners is None or not hasattr(assigners, "SAAssigner"):
        raise InputError("SA/LNS assignment is not available yet; use --mrta greedy", field="mrta")
    from heuristics.sa import SAParams

    return assigners.SAAssigner(  # type: ignore[no-any-return,unused-ignore]
        SAParams(time_limit=cfg.mrta_time_limit, iterations=cfg.mrta_iterations)
    )


def simulate(
    inst: Instance,
    config: SimConfig,
    seed: int,
    plan: Plan | None = None,
    trace: ReceptionTrace | None = None,
) -> EpisodeResult:
    """Run one episode. ``plan`` replaces the assigner (replayed restricted to each release's
    tasks); ``trace`` replaces the trace that ``config`` describes (comm only)."""
    from heuristics.policies import make_policy

    wall0 = time.perf_counter()
    if seed < 0:
        raise InputError("seed must be >= 0", field="seed")
    grid = Grid.of(inst)
    if config.scheme == "comm" and trace is None:
        trace = build_trace(inst, config, stream(seed, Domain.CHANNEL))
    if trace is not None and trace.n_agents != inst.n_agents:
        raise InputError(
            f"trace has {trace.n_agents} AGVs, the instance {inst.n_agents}", field="trace"
        )
    assigner: TaskAssigner = (
        FixedPlanAssigner(inst, plan) if plan is not None else make_assigner(config)
    )
    gate = None
    if trace is not None:
        busy = config.channel is not None and parse_channel_spec(config.channel).senders == "busy"
        trace = gate = UplinkGate(trace, busy_only=busy)
    policy = make_policy(inst, grid, config, trace)
    orders = plan.station_orders if plan is not None and config.keep_station_orders else None
    res = run_episode(
        inst,
        config,
        grid,
        assigner,
        policy,
        stream(seed, Domain.ASSIGNER),
        stream(seed, Domain.JITTER),
        station_orders=orders,
        gate=gate,
    )
    res.metrics["runtime_s"] = round(time.perf_counter() - wall0, 6)
    res.metrics["scheme"] = config.scheme
    res.metrics["seed"] = seed
    return res


SCHEME_VARIANTS: dict[str, dict[str, object]] = {
    "uncontrolled": {"scheme": "uncontrolled"},
    "local": {"scheme": "local"},
    "comm": {"scheme": "comm"},
    "comm-s0.1": {"scheme": "comm", "sigma": 0.1},
    "comm-s0.3": {"scheme": "comm", "sigma": 0.3},
}


def compare(
    agents: list[int],
    seeds: list[int],
    variants: list[str],
    mrta: str = "greedy",
    preset: str = "paper",
) -> list[dict[str, object]]:
    """One row per (K, seed, variant): the paper preset instance of that seed, simulated."""
    from instances.generate import config_for, generate

    rows: list[dict[str, object]] = []
    for k in agents:
        for seed in seeds:
            inst = generate(config_for(preset, agents=k, seed=seed))  # type: ignore[arg-type]
            for name in variants:
                cfg = SimConfig(mrta=mrta, **SCHEME_VARIANTS[name])  # type: ignore[arg-type]
                m = simulate(inst, cfg, seed).metrics
                rows.append({"agents": k, "seed": seed, "variant": name, **m})
    return rows


def gap_rows(seeds: list[int], time_limit: float = 10.0) -> list[dict[str, object]]:
    """Small preset (K=2): CP-SAT optimum, greedy estimate, and simulated makespans (online
    greedy MRTA, and the optimal plan replayed) under each scheme."""
    from instances.evaluate import evaluate
    from instances.generate import config_for, generate
    from models.cpsat import solve_cpsat
    from models.params import ExactParams

    rows: list[dict[str, object]] = []
    for seed in seeds:
        inst = generate(config_for("small", seed=seed))
        opt = solve_cpsat(inst, ExactParams(time_limit=time_limit))
        row: dict[str, object] = {
            "seed": seed,
            "status": opt.status,
            "optimum": opt.makespan,
            "greedy_est": evaluate(inst, greedy_plan(inst)).makespan,
        }
        for scheme in ("uncontrolled", "local", "comm"):
            cfg = SimConfig(scheme=scheme, mrta="greedy")
            row[f"{scheme}_online"] = simulate(inst, cfg, seed).metrics["makespan"]
            row[f"{scheme}_replay"] = simulate(inst, cfg, seed, plan=opt.plan).metrics["makespan"]
        rows.append(row)
    return rows


def _main(argv: list[str] | None = None) -> None:
    """``python -m bench.simulate --agents 10,40 --seeds 0,1,2 --variants local,comm``:
    prints JSON lines, one per episode, then a mean-makespan table."""
    import argparse
    import json
    import statistics

    ap = argparse.ArgumentParser(prog="python -m bench.simulate")
    ap.add_argument("--agents", default="10,20,30,40")
    ap.add_argument("--seeds", default="0,1,2")
    ap.add_argument("--variants", default="uncontrolled,local,comm")
    ap.add_argument("--mrta", default="greedy", choices=["greedy", "sa"])
    ap.add_argument("--gap", action="store_true", help="small-preset optimum vs simulated")
    a = ap.parse_args(argv)
    if a.gap:
        rows = gap_rows([int(x) for x in a.seeds.split(",")])
        keys = list(rows[0])
        print("| " + " | ".join(keys) + " |")
        print("|" + "---|" * len(keys))
        for r in rows:
            print("| " + " | ".join(str(r[k]) for k in keys) + " |")
        return
    ks = [int(x) for x in a.agents.split(",")]
    rows = compare(ks, [int(x) for x in a.seeds.split(",")], a.variants.split(","), a.mrta)
    for r in rows:
        print(json.dumps(r), flush=True)
    names = a.variants.split(",")
    print("| K | " + " | ".join(names) + " |")
    print("|---|" + "---|" * len(names))
    for k in ks:
        cells = []
        for name in names:
            ms = [
                float(r["makespan"])  # type: ignore[arg-type]
                for r in rows
                if r["agents"] == k and r["variant"] == name
            ]
            fails = sum(
                1 for r in rows if r["agents"] == k and r["variant"] == name and r["failed"]
            )
            cells.append(f"{statistics.mean(ms):.1f}" + (f" ({fails} failed)" if fails else ""))
        print(f"| {k} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    _main()
