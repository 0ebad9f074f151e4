"""The sweeps of ``agvbench table``: what each stand-alone table computes, as blocks of
registered run kinds (:mod:`bench.experiments.runs`) that the runner executes into a store
like any sweep (resumable, ``--workers N``); :mod:`bench.report` renders the stored rows.

Every block carries point labels the table is drawn from: ``case`` (the table's row order),
the instance's name and the run's role (``run``); nothing else of the table is kept outside
the store. Exact runs go through the method registry with :func:`exact_params`: the exact
model alone (no SA/LNS start), as the tables always solved it.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from bench.experiments.cases import ROOT
from bench.experiments.files import file_spec, reference_cases
from bench.experiments.gap_sweep import compared_methods
from bench.experiments.plan import Axis, Block, Sweep
from bench.references import load_references, plan_path, set_files
from instances.errors import InputError
from instances.generate import config_for, generate
from instances.io import load_instance
from models.params import WALL_CAP

SETS = ROOT / "instances" / "sets"
SMALL = SETS / "small"
SCHEMES = ("uncontrolled", "local", "comm")
SCHEME_VARIANTS: dict[str, dict[str, object]] = {
    "uncontrolled": {"scheme": "uncontrolled"},
    "local": {"scheme": "local"},
    "comm": {"scheme": "comm"},
    "comm-s0.1": {"scheme": "comm", "sigma": 0.1},
    "comm-s0.3": {"scheme": "comm", "sigma": 0.3},
}
FCFS: dict[str, bool | int] = {"station_orders": False, "early_resupply": False}
SA_SPACES: dict[str, dict[str, bool | int]] = {  # agvbench table sa's three SA/LNS set-ups
    "default": {},
    "fcfs": FCFS,
    "paper x1": {"station_orders": True, "early_resupply": True, "steps": 1, "restarts": 1},
}
SA_CAP = {"time_limit": 60.0}  # SA/LNS's wall cap in the tables: its own stop ends it first


def exact_params(work: float, threads: int | None = None) -> dict[str, Any]:
    """The cpsat/milp registry parameters of the exact model alone within ``work`` units
    (:func:`models.params.budgeted`: a wall cap ten times as long, at least the default)."""
    out: dict[str, Any] = {"work": work, "time_limit": max(10.0 * work, WALL_CAP)}
    if threads is not None:
        out["threads"] = threads
    return {**out, "sa_start": False}


def _sweep(name: str, title: str, blocks: list[Block], metrics: tuple[str, ...]) -> Sweep:
    return Sweep(f"table-{name}", title, tuple(blocks), metrics, figure="table")


def _variants(name: str, parts: dict[str, dict[str, Any]]) -> tuple[Axis, ...]:
    return (Axis(name, tuple(parts), variants=parts),)


# ---------------------------------------------------------------------- exact
def set_files_in_order(set_dir: Path) -> list[Path]:
    """A folder's instance files: manifest order by (tasks, K, seed), else by name."""
    manifest = set_dir / "manifest.json"
    if manifest.exists():
        entries = json.loads(manifest.read_text())["files"]
        entries.sort(key=lambda e: (e["tasks"], e["agents"], e["seed"]))
        return [set_dir / e["file"] for e in entries]
    return sorted(set_dir.glob("*.json"))


def exact_cases(
    set_dir: Path, lines: Sequence[int], agents: Sequence[int], seeds: Sequence[int]
) -> list[tuple[dict[str, Any], dict[str, Any]]]:
    """``(point, instance spec)`` of the files of ``set_dir``, or (when ``lines`` is given)
    of small-preset instances generated for every (lines, K, seed)."""
    if not lines:
        files = set_files_in_order(set_dir)
        return [({"instance": p.stem, "generated": False}, file_spec(p)) for p in files]
    out = []
    for n_lines in lines:
        for k in agents:
            for seed in seeds:
                spec = {"preset": "small", "agents": k, "lines": n_lines, "seed": seed}
                out.append(({"instance": f"small-s{seed}-k{k}", "generated": True}, spec))
    return out


def exact_sweep(
    cases: list[tuple[dict[str, Any], dict[str, Any]]],
    threads: int,
    cpsat_limit: float,
    milp_limit: float,
) -> Sweep:
    """Greedy, CP-SAT and MILP on each case (``run`` = the method)."""
    runs: dict[str, dict[str, Any]] = {
        "greedy": {"method": "greedy"},
        "cpsat": {"method": "cpsat", "params": exact_params(cpsat_limit, threads)},
        "milp": {"method": "milp", "params": exact_params(milp_limit, threads)},
    }
    blocks = [
        Block("solve", {"instance": spec}, _variants("run", runs), (0,), {"case": i, **point})
        for i, (point, spec) in enumerate(cases)
    ]
    return _sweep("exact", "Exact models side by side", blocks, ("makespan", "time_s"))


# ---------------------------------------------------------------------- sa
def sa_small_cases(set_dir: Path, extra: Sequence[int]) -> list[tuple[str, int, dict[str, Any]]]:
    """``(name, K, spec)``: the 12-task K in {2, 3} files of ``set_dir``'s manifest and the
    small-preset instances (6 lines) of the ``extra`` seeds not shipped, by (K, name)."""
    out: list[tuple[str, int, dict[str, Any]]] = []
    shipped: set[tuple[int, int]] = set()
    manifest = set_dir / "manifest.json"
    if manifest.exists():
        for e in json.loads(manifest.read_text())["files"]:
            if e["tasks"] == 12 and e["agents"] in (2, 3):
                inst = load_instance(set_dir / e["file"])
                out.append((inst.name, inst.n_agents, file_spec(set_dir / e["file"])))
                shipped.add((e["agents"], e["seed"]))
    for seed in extra:
        for k in (2, 3):
            if (k, seed) not in shipped:
                spec = {"preset": "small", "agents": k, "lines": 6, "seed": seed}
                name = generate(config_for("small", agents=k, lines=6, seed=seed)).name
                out.append((name, k, spec))
    return sorted(out, key=lambda c: (c[1], c[0]))


def sa_sweep(
    small: list[tuple[str, int, dict[str, Any]]],
    sa_seeds: int,
    first_seed: int,
    alpha: float,
    cpsat_limit: float,
    paper_seeds: Sequence[int],
    paper_agents: int,
) -> Sweep:
    """Small part (``part`` = small): CP-SAT's optimum and greedy per instance, SA/LNS in each
    space of :data:`SA_SPACES` per seed; paper part: greedy and SA/LNS per preset seed."""
    fixed: dict[str, dict[str, Any]] = {
        "optimum": {"method": "cpsat", "params": exact_params(cpsat_limit)},
        "greedy": {"method": "greedy"},
    }
    spaces = {
        n: {"method": "sa", "params": {"alpha": alpha, **SA_CAP, **kw}}
        for n, kw in SA_SPACES.items()
    }
    seeds = tuple(range(first_seed, first_seed + sa_seeds))
    blocks: list[Block] = []
    for i, (name, k, spec) in enumerate(small):
        point = {"part": "small", "case": i, "instance": name, "K": k}
        blocks.append(Block("solve", {"instance": spec}, _variants("run", fixed), (0,), point))
        blocks.append(Block("solve", {"instance": spec}, _variants("run", spaces), seeds, point))
    paper: dict[str, dict[str, Any]] = {"greedy": {"method": "greedy"}}
    paper["sa"] = {"method": "sa", "params": dict(SA_CAP)}
    for j, seed in enumerate(paper_seeds):
        name = generate(config_for("paper", agents=paper_agents, seed=seed)).name
        base = {"instance": {"preset": "paper", "agents": paper_agents}}
        point = {"part": "paper", "case": len(small) + j, "instance": name}
        blocks.append(Block("solve", base, _variants("run", paper), (seed,), point))
    return _sweep("sa", "SA/LNS quality", blocks, ("makespan", "time_s"))


# ---------------------------------------------------------------------- sa-floor, schemes
def sa_floor_sweep(agents: Sequence[int], seeds: Sequence[int]) -> Sweep:
    """Per K: comm episodes with greedy and with SA/LNS task assignment (``mrta``), the
    paper-preset instance of each seed, the same episode seed."""
    mrta = (Axis("mrta", ("greedy", "sa"), paths=("sim.mrta",)),)
    blocks = [
        Block(
            "episode",
            {"instance": {"preset": "paper", "agents": k}, "sim": {"scheme": "comm"}},
            mrta,
            tuple(seeds),
            {"case": i, "K": k},
        )
        for i, k in enumerate(agents)
    ]
    return _sweep("sa-floor", "SA/LNS vs greedy on the floor", blocks, ("makespan",))


def schemes_sweep(
    agents: Sequence[int], seeds: Sequence[int], variants: Sequence[str], mrta: str
) -> Sweep:
    """Per K, seed and scheme variant (:data:`SCHEME_VARIANTS`): one paper-preset episode."""
    parts = {v: {"sim": dict(SCHEME_VARIANTS[v])} for v in variants}
    blocks = [
        Block(
            "episode",
            {"instance": {"preset": "paper", "agents": k}, "sim": {"mrta": mrta}},
            _variants("variant", parts),
            tuple(seeds),
            {"case": i, "K": k},
        )
        for i, k in enumerate(agents)
    ]
    return _sweep("schemes", "Schemes side by side", blocks, ("makespan",))


def sim_gap_sweep(seeds: Sequence[int], work: float = 10.0) -> Sweep:
    """Per small-preset seed (K = 2): CP-SAT's plan replayed under each scheme, greedy's
    estimate, and the online greedy episodes under each scheme."""
    inst = {"instance": {"preset": "small"}}
    replay = {**inst, "method": "cpsat", "params": exact_params(work), "schemes": list(SCHEMES)}
    online = (Axis("scheme", SCHEMES, paths=("sim.scheme",)),)
    blocks: list[Block] = []
    greedy = {"sim": {"mrta": "greedy"}}
    for i, seed in enumerate(seeds):
        run = (seed,)
        blocks += [
            Block("replay", {**replay, **greedy}, (), run, {"case": i, "run": "replay"}),
            Block("greedy", inst, (), run, {"case": i, "run": "greedy"}),
            Block("episode", {**inst, **greedy}, online, run, {"case": i, "run": "online"}),
        ]
    return _sweep("sim-gap", "Small preset: optimum against the floor", blocks, ("makespan",))


# ---------------------------------------------------------------------- the shipped sets
def references(name: str) -> dict[str, int]:
    """``instance name -> best_makespan`` of a shipped set."""
    refs = load_references(SETS / name)
    if not refs:
        raise InputError(f"no references.json for set {name!r} ({SETS / name})", field="--sets")
    return {n: int(e["best_makespan"]) for n, e in refs.items()}


def sa_sets_sweep(sets: Sequence[str], seeds: Sequence[int]) -> Sweep:
    """SA/LNS (default parameters, the 60 s cap that never binds) on every referenced
    instance of each set, each seed; the point carries the best known makespan."""
    blocks: list[Block] = []
    for name in sets:
        for stem, best in references(name).items():
            spec = file_spec(SETS / name / f"{stem}.json")
            point = {"case": len(blocks), "set": name, "instance": stem, "best": best}
            base = {"instance": spec, "method": "sa", "params": dict(SA_CAP)}
            blocks.append(Block("solve", base, (), tuple(seeds), point))
    return _sweep("sa-sets", "SA/LNS on the shipped sets", blocks, ("makespan", "cpu_s"))


def bound_probe_sweep(sets: Sequence[str], min_agents: int, relax_s: float, step: int) -> Sweep:
    """A ``bound_probe`` run for every entry of each set's references that is not optimal,
    of an instance with at least ``min_agents`` AGVs."""
    blocks: list[Block] = []
    for name in sets:
        set_dir = SETS / name
        refs = load_references(set_dir)
        if not refs:
            raise InputError(f"no references.json for set {name!r} ({set_dir})", field="--sets")
        for f in set_files(set_dir):
            entry = refs.get(f.stem)
            if entry is None or entry["status"] == "optimal":
                continue
            if load_instance(f).n_agents >= min_agents:
                base: dict[str, Any] = {"instance": file_spec(f), "relax_s": relax_s}
                base.update(plan=file_spec(plan_path(set_dir, f.stem)), step=step)
                point = {"case": len(blocks), "set": name, "instance": f.stem}
                blocks.append(Block("bound_probe", base, (), (0,), point))
    return _sweep("bound-probes", "Bound probes", blocks, ("best", "lower_bound"))


def reference_gap_sweep(sets: Sequence[str], methods: Sequence[str], seed: int) -> Sweep:
    """The gap sweep's reference stage for one seed: each method on every referenced
    instance of each set, with the full gap sweep's parameters."""
    values = compared_methods(methods, False)
    blocks: list[Block] = []
    for name in sets:
        cases = reference_cases(name, quick=False)
        base = {"stage": "reference", "methods": values}
        point = {"case": len(blocks), "set": name}
        blocks.append(Block("gap", base, _variants("instance", cases), (seed,), point))
    return _sweep("reference-gaps", "Gaps to the references", blocks, ("n_agents",))
