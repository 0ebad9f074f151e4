"""Build a set's reference file through the runner and the results store (``agvbench
references``): one run per instance not yet optimal, merged into ``references.json``. Above
:mod:`bench.references` (the file format and the reference run kind), which the runner's
workers import."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from bench.experiments.cases import ROOT, file_sha256
from bench.experiments.plan import RunSpec
from bench.experiments.runner import Summary, run_specs
from bench.experiments.store import Store
from bench.references import (
    KIND,
    MACHINERY,
    clean_version,
    load_references,
    merge,
    migrate_entry,
    plan_path,
    set_files,
    write_references,
)
from instances.build_sets import MANIFEST, SETS_DIR
from instances.errors import InputError
from instances.io import dumps, write_atomic


def specs(
    set_dir: Path,
    time_limit: float,
    threads: int,
    polish: dict[str, Any] | None = None,
    work: float | None = None,
    regenerate: bool = False,
) -> list[RunSpec]:
    """One run per instance whose entry is not optimal yet (an optimal one cannot improve;
    with ``regenerate`` every instance).
    A ``polish`` run's key holds the stored best plan's hash: a new best plan is a new run."""
    refs = load_references(set_dir)
    out = []
    for path in set_files(set_dir):
        if refs.get(path.stem, {}).get("status") == "optimal" and not regenerate:
            continue
        rel = path.resolve().relative_to(ROOT).as_posix()
        cfg: dict[str, Any] = {
            "instance": {"file": rel, "sha256": file_sha256(path)},
            "time_limit": time_limit,
            "threads": threads,
            "machinery": MACHINERY,
        }
        if work is not None:
            cfg["work"] = work
        if polish:
            best = plan_path(set_dir, path.stem)
            cfg["polish"] = {**polish, "start": file_sha256(best) if best.is_file() else None}
        out.append(RunSpec(KIND, cfg, 0, {"instance": path.stem}))
    return out


def build_references(
    set_name: str,
    store: Store,
    time_limit: float = 60.0,
    threads: int = 2,
    workers: int = 1,
    progress: bool = True,
    root: Path = SETS_DIR,
    polish: dict[str, Any] | None = None,
    work: float | None = None,
    allow_dirty: bool = False,
    regenerate: bool = False,
) -> tuple[list[str], Summary]:
    """Run (or reuse) every instance of the set not yet optimal and improve its reference
    file (``polish``: see :func:`bench.reference_run._polish`; ``work``: CP-SAT's
    deterministic budget, else its default; ``regenerate``: rerun every instance and record
    the provenance of each run that matches a side, :func:`merge`). Refuses a tree with
    uncommitted changes unless ``allow_dirty``: a reference names the code that made it.
    Returns the changed entries and the runs' summary (its ``failed`` runs improved
    nothing)."""
    set_dir = root / set_name
    if not (set_dir / MANIFEST).is_file():
        raise InputError(f"no shipped set {set_name!r} under {root}", field="SET")
    version = clean_version(allow_dirty)  # of the code that runs, read before the runs
    planned = specs(set_dir, time_limit, threads, polish, work, regenerate)
    summary = run_specs(planned, store, workers, None, progress, f"references {set_name}")
    done = {r.key: r for r in store.rows() if r.status == "done"}
    refs = {n: migrate_entry(e) for n, e in load_references(set_dir).items()}
    lines = []
    for spec in planned:
        row = done.get(spec.key)
        if row is None:
            continue
        name = row.metrics["instance"]
        entry, changed = merge(refs.get(name), row.metrics, row.version or version, regenerate)
        if changed:
            plan = row.metrics["plan"]
            if plan is not None and "best_makespan" in changed[0]:
                write_atomic(plan_path(set_dir, name), dumps(json.loads(plan), split=frozenset()))
            lines.append(f"{name}: {', '.join(changed)} ({entry['status']})")
        refs[name] = entry
    write_references(set_dir, set_name, refs)
    return lines, summary
