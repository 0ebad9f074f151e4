"""Build (or check) the shipped instance sets under ``instances/sets/``.

    agvbench generate-set                 # rebuild every set and its manifest
    agvbench generate-set --set small     # one set
    agvbench generate-set --check         # regenerate in memory, compare sha256

Everything is deterministic: the same code gives byte-identical files and manifests (the
manifest holds no timestamps), so a rebuild leaves ``git status`` clean.
"""

from __future__ import annotations

import hashlib
import sys
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from instances.errors import InputError
from instances.generate import Preset, config_for, generate
from instances.io import dumps, instance_to_json, read_json, write_atomic
from instances.writers import stray_temp_files

SETS_DIR = Path(__file__).parent / "sets"
MANIFEST = "manifest.json"
REFERENCES = "references.json"  # written by ``agvbench references`` (bench/references.py)
PLAN_SUFFIX = ".plan.json"  # the reference plans beside it
BUILD_COMMAND = "agvbench generate-set --set {name}"
PAPER_AGENTS = (2, 5, 10, 20, 30, 40, 50, 60, 80, 100)
SMALL_AGENTS = (2, 3, 4)
SMALL_TASKS = (4, 8, 12)  # 2 tasks per line -> 2, 4, 6 lines
MEDIUM_AGENTS = (2, 3, 4, 6)
MEDIUM_TASKS = (16, 24, 32, 40, 60)  # small preset, 2 tasks per line -> 8..30 lines
MEDIUM_SEEDS = (0, 1)


@dataclass(frozen=True)
class Entry:
    """One file of a set: its name and the generator overrides that make it."""

    file: str
    preset: Preset
    overrides: dict[str, int | str]

    def cli(self, set_name: str) -> str:
        flags = " ".join(f"--{k.replace('_', '-')} {v}" for k, v in self.overrides.items())
        stem = self.file.removesuffix(".json")
        return f"agvbench generate --preset {self.preset} {flags} --name {stem} -o {stem}.json"


def small_entries() -> list[Entry]:
    return [
        Entry(
            f"small-s{s}-k{k}-m{m}.json",
            "small",
            {"agents": k, "lines": m // 2, "tasks_per_line": 2, "seed": s},
        )
        for s in (0, 1)
        for k in SMALL_AGENTS
        for m in SMALL_TASKS
    ]


def medium_entries() -> list[Entry]:
    return [
        Entry(
            f"medium-s{s}-k{k}-m{m}.json",
            "small",
            {"agents": k, "lines": m // 2, "tasks_per_line": 2, "seed": s},
        )
        for s in MEDIUM_SEEDS
        for k in MEDIUM_AGENTS
        for m in MEDIUM_TASKS
    ]


def paper_entries() -> list[Entry]:
    return [
        Entry(f"paper-s{s}-k{k}.json", "paper", {"agents": k, "seed": s})
        for s in range(5)
        for k in PAPER_AGENTS
    ]


MAPS = ("empty-32-32.map", "random-32-32-20.map", "room-32-32-4.map", "warehouse.map")
MAP_AGENTS = (10, 30)


def map_entries() -> list[Entry]:
    """Paper preset (tasks, batches, payload) on the shipped maps (instances/maps/)."""
    return [
        Entry(
            f"{m.removesuffix('.map')}-s{s}-k{k}.json", "paper", {"map": m, "agents": k, "seed": s}
        )
        for m in MAPS
        for s in (0, 1)
        for k in MAP_AGENTS
    ]


SETS = {
    "small": small_entries,
    "medium": medium_entries,
    "paper": paper_entries,
    "maps": map_entries,
}
DESCRIPTIONS = {
    "small": "For exact solving: small preset (7x5 floor, 2 tasks per line, 1 batch), "
    "seeds {0,1} x K {2,3,4} x tasks {4,8,12}.",
    "medium": "The exact frontier: small preset floor (7x5, 2 tasks per line, 1 batch) with "
    "more lines, seeds {0,1} x K {2,3,4,6} x tasks {16,24,32,40,60}.",
    "paper": "Paper preset (DESIGN section 9: 10x10, 60 lines x 4 tasks, 4 batches), "
    "K {2,5,10,20,30,40,50,60,80,100} x seeds 0..4.",
    "maps": "Paper preset tasks on the shipped MovingAI/MAPD floors (instances/maps: empty, "
    "random and room 32x32, the 35x21 MAPD warehouse), stations by the placement rule of "
    "instances.maps, K {10,30} x seeds {0,1}.",
}


def instance_files(folder: Path) -> list[Path]:
    """The instance files in a set folder (not its manifest, reference file or plans)."""
    return sorted(
        p
        for p in folder.glob("*.json")
        if p.name not in (MANIFEST, REFERENCES) and not p.name.endswith(PLAN_SUFFIX)
    )


def render(entry: Entry) -> str:
    """The exact file text of ``entry`` (the instance is named after its file)."""
    inst = generate(config_for(entry.preset, **entry.overrides))
    return instance_to_json(replace(inst, name=entry.file.removesuffix(".json")))


def sha256(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def manifest(name: str, rows: list[dict[str, Any]]) -> dict[str, Any]:
    return {
        "format": "agvbench-set-manifest",
        "version": 1,
        "set": name,
        "description": DESCRIPTIONS[name],
        "command": BUILD_COMMAND.format(name=name),
        "files": rows,
    }


def build(name: str, root: Path = SETS_DIR) -> list[dict[str, Any]]:
    """Write every file of set ``name`` and its manifest under ``root/name``; return the rows."""
    out = root / name
    rows = []
    for e in SETS[name]():
        text = render(e)
        write_atomic(out / e.file, text)
        rows.append(_row(e, name, text))
    write_atomic(out / MANIFEST, dumps(manifest(name, rows)))
    return rows


def _row(e: Entry, set_name: str, text: str) -> dict[str, Any]:
    cfg = config_for(e.preset, **e.overrides)
    n_tasks = cfg.lines * cfg.tasks_per_line
    return {
        "file": e.file,
        "agents": cfg.agents,
        "tasks": n_tasks,
        "seed": cfg.seed,
        "overrides": e.overrides,
        "config": cfg.model_dump(mode="json", exclude_none=True),
        "command": e.cli(set_name),
        "sha256": sha256(text),
    }


def check(name: str, root: Path = SETS_DIR) -> list[str]:
    """Problems with set ``name`` on disk: missing files, hash mismatches, stale manifest,
    temporary files a killed writer left (``references``, ``generate-set``)."""
    problems = [
        f"{p}: a temporary file left by a killed writer" for p in stray_temp_files(root / name)
    ]
    man_path = root / name / MANIFEST
    try:
        man = read_json(man_path)
    except InputError as e:
        return [e.one_line()]
    listed = {r["file"]: r["sha256"] for r in man.get("files", [])}
    for entry in SETS[name]():
        path = root / name / entry.file
        text = render(entry)
        if listed.get(entry.file) != sha256(text):
            problems.append(f"{man_path}: entry for {entry.file} is missing or stale")
        if not path.is_file():
            problems.append(f"{path}: missing")
        elif path.read_text(encoding="utf-8") != text:
            problems.append(f"{path}: differs from a fresh generation")
    return problems


def build_or_check(names: list[str], root: Path, verify: bool) -> int:
    """Build the named sets under ``root`` (or, with ``verify``, report on stderr how they
    differ from a fresh generation); the exit code of ``agvbench generate-set``."""
    if verify:
        problems = [p for n in names for p in check(n, root)]
        for p in problems:
            print(p, file=sys.stderr)
        print(f"{len(problems)} problem(s) in {', '.join(names)}")
        return 1 if problems else 0
    for n in names:
        rows = build(n, root)
        print(f"{n}: {len(rows)} files -> {root / n}")
    return 0


if __name__ == "__main__":  # the old spelling (until issue 26): one line, no second parser
    print(
        "python -m instances.build_sets: use agvbench generate-set [--set S] [--check]",
        file=sys.stderr,
    )
    sys.exit(2)
