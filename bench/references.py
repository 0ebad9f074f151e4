"""Reference solutions of the shipped sets: ``instances/sets/<set>/references.json``.

In the style of the best-known-solution files of CVRPLIB: one entry per instance with
``instance``, ``best_makespan``, ``lower_bound``, ``status`` (``optimal`` when they meet, else
``bounded``), and the provenance of the plan and of the bound, each kept apart
(``plan_provenance``, ``bound_provenance``: ``method``, ``budget``, ``runtime_s``,
``threads``, ``versions`` of the run that found it; :data:`PROVENANCE`), so a bound-only
improvement keeps the plan's. The plan of ``best_makespan`` is ``<instance>.best.plan.json``
beside it (with the evaluator's times). A release is built from a clean tree:
:func:`bench.reference_sets.build_references` refuses a ``-dirty`` code version unless told
otherwise (:func:`clean_version`).

``build_references`` runs :func:`bench.reference_run.reference_run` (SA/LNS, then CP-SAT
warm-started from it, :mod:`bench.hybrid`) on every instance of the set through the results
store, so an interrupted build resumes and a rerun with the same settings recomputes
nothing. It only ever improves an entry: a smaller makespan replaces the plan, a higher bound
the bound; it returns one line per entry that changed.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from bench.experiments.store import code_version
from instances.build_sets import MANIFEST, PLAN_SUFFIX, REFERENCES, SETS_DIR
from instances.errors import InputError
from instances.evaluate import evaluate
from instances.io import dumps, plan_from_dict, read_json, write_atomic
from instances.model import Instance
from instances.validate import validate_schedule

KIND = "reference"
# part of every run's key: bump it when the exact machinery changes, so that a rebuild with
# the same settings reruns instead of reusing rows the older code made (2: resupply work bound;
# 3: route-length LP bound; 4: the bound-proving CP-SAT portfolio; 5: time-indexed bound)
MACHINERY = 5
FORMAT = "agvbench-references"
VERSION = 2  # 2: plan_provenance and bound_provenance (1: one flat provenance per entry)
FIELDS = (
    "instance",
    "best_makespan",
    "lower_bound",
    "status",
    "plan_provenance",
    "bound_provenance",
)
# what each of plan_provenance and bound_provenance holds
PROVENANCE = ("method", "budget", "runtime_s", "threads", "versions")


def plan_path(set_dir: Path, instance: str) -> Path:
    return set_dir / f"{instance}.best{PLAN_SUFFIX}"


def set_files(set_dir: Path) -> list[Path]:
    """The instance files of a set, in manifest order."""
    man = read_json(set_dir / MANIFEST)
    return [set_dir / row["file"] for row in man["files"]]


def load_references(set_dir: Path) -> dict[str, dict[str, Any]]:
    """Entries by instance name ({} when the set has no reference file yet)."""
    path = set_dir / REFERENCES
    if not path.is_file():
        return {}
    return {e["instance"]: e for e in read_json(path)["entries"]}


def merge(
    old: dict[str, Any] | None, new: dict[str, Any], version: str, regenerate: bool = False
) -> tuple[dict[str, Any], list[str]]:
    """``old`` improved by the run ``new``: the entry and what changed (empty: nothing). A
    better plan replaces the plan and its provenance, a higher bound the bound and its
    provenance; the other side keeps its own. ``regenerate``: a run that matches a side
    (same makespan, same bound) also replaces that side's provenance (a rebuild from a clean
    tree). ``version``: the code version, for a run that did not record its versions."""
    entry = dict(old) if old else {"instance": new["instance"], "best_makespan": None}
    entry.setdefault("lower_bound", None)
    changed = []

    def provenance(method: str) -> dict[str, Any]:
        versions = new.get("versions") or {"agvbench": version}
        got = {"method": method, "budget": new.get("budget"), "versions": versions}
        return {**got, "runtime_s": new["runtime_s"], "threads": new["threads"]}

    best, lb = entry["best_makespan"], entry["lower_bound"]
    if new["plan"] is not None and (
        best is None or new["makespan"] < best or (regenerate and new["makespan"] == best)
    ):
        changed.append(f"best_makespan {best} -> {new['makespan']}")
        entry.update(best_makespan=new["makespan"], plan_provenance=provenance(new["method"]))
    if new["bound"] is not None and (
        lb is None or new["bound"] > lb or (regenerate and new["bound"] == lb)
    ):
        changed.append(f"lower_bound {lb} -> {new['bound']}")
        entry.update(lower_bound=new["bound"], bound_provenance=provenance(new["bound_method"]))
    best, lb = entry["best_makespan"], entry["lower_bound"]
    entry["status"] = "optimal" if best is not None and lb is not None and best <= lb else "bounded"
    return {k: entry.get(k) for k in FIELDS}, changed


def migrate_entry(entry: dict[str, Any]) -> dict[str, Any]:
    """An entry of the older flat format (``method``, ``bound_method``, ``runtime_s``,
    ``threads``, ``code_version`` of the last run that changed either side) in the current
    one. That run is known for neither side alone, so both keep its values, marked
    ``"recorded": "last change of the entry"``; no budget or package versions were kept."""
    if "plan_provenance" in entry:
        return {k: entry.get(k) for k in FIELDS}
    shared = {
        "budget": None,
        "runtime_s": entry.get("runtime_s"),
        "threads": entry.get("threads"),
        "versions": {"agvbench": entry.get("code_version")},
        "recorded": "last change of the entry",
    }
    out = {k: entry.get(k) for k in FIELDS[:4]}
    out["plan_provenance"] = {"method": entry.get("method"), **shared}
    out["bound_provenance"] = {"method": entry.get("bound_method"), **shared}
    return out


def clean_version(allow_dirty: bool) -> str:
    """The code version, refused when the tree has uncommitted changes (``-dirty``) unless
    ``allow_dirty``: a reference must name the code that made it."""
    version = code_version()
    if version.endswith("-dirty") and not allow_dirty:
        raise InputError(
            f"the source tree has uncommitted changes ({version}): commit first, so that "
            "the references name the code that made them (or --allow-dirty)",
            field="--allow-dirty",
        )
    return version


def write_references(set_dir: Path, set_name: str, refs: dict[str, dict[str, Any]]) -> None:
    order = [p.stem for p in set_files(set_dir)]
    entries = [refs[n] for n in order if n in refs]
    doc = {"format": FORMAT, "version": VERSION, "set": set_name, "entries": entries}
    write_atomic(set_dir / REFERENCES, dumps(doc))


def migrate_references(set_name: str, root: Path = SETS_DIR, allow_dirty: bool = False) -> int:
    """Rewrite a set's reference file in the current format (:func:`migrate_entry`), from a
    clean tree; nothing is solved. Returns how many entries it holds."""
    clean_version(allow_dirty)
    set_dir = root / set_name
    if not (set_dir / MANIFEST).is_file():
        raise InputError(f"no shipped set {set_name!r} under {root}", field="SET")
    refs = {n: migrate_entry(e) for n, e in load_references(set_dir).items()}
    write_references(set_dir, set_name, refs)
    return len(refs)


def check_entry(inst: Instance, set_dir: Path, entry: dict[str, Any]) -> list[str]:
    """Problems with one entry: its plan must evaluate feasible to ``best_makespan`` and pass
    the validator, and ``lower_bound <= best_makespan``."""
    path = plan_path(set_dir, entry["instance"])
    data = plan_from_dict(read_json(path), inst, str(path))
    sched = evaluate(inst, data.plan)
    out = [f"{path}: {v}" for v in validate_schedule(inst, sched)]
    if sched.makespan != entry["best_makespan"]:
        out.append(f"{path}: makespan {sched.makespan} != best_makespan {entry['best_makespan']}")
    if entry["lower_bound"] is not None and entry["lower_bound"] > sched.makespan:
        out.append(f"{entry['instance']}: lower_bound above the makespan")
    return out
