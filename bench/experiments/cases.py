"""The instance a run names, and paths into the source tree (below every run kind, sweep and
reference module: each of them reads cases, none of them is read here)."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

from instances.errors import InputError
from instances.generate import config_for, generate
from instances.io import load_instance
from instances.model import Instance

ROOT = Path(__file__).resolve().parents[2]


def file_sha256(path: str | Path) -> str:
    return hashlib.sha256(resolve_path(path).read_bytes()).hexdigest()


def resolve_path(path: str | Path) -> Path:
    """A relative path is taken from the current directory, else from the source tree."""
    p = Path(path)
    if p.is_absolute() or p.exists():
        return p
    return ROOT / p


def load_case(spec: dict[str, Any], seed: int) -> Instance:
    """The instance a spec names (see :mod:`bench.experiments.runs`)."""
    if "file" in spec:
        path = resolve_path(spec["file"])
        want = spec.get("sha256")
        if want and file_sha256(path) != want:
            raise InputError(f"{path} changed since the sweep was planned", field="instance.file")
        inst: Instance = load_instance(path)
        return inst
    overrides = {k: v for k, v in spec.items() if k not in ("preset", "seed")}
    gen_seed = int(spec.get("seed", seed))
    return generate(config_for(spec.get("preset", "paper"), seed=gen_seed, **overrides))
