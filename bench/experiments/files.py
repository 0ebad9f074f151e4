"""Experiments as files: a TOML file describes a :class:`~bench.experiments.plan.Sweep`.

The named sweeps are such files, shipped in ``bench/experiments/named/``; a user's file runs
through the same runner, store, resume, backends and report (``agvbench sweep --config
FILE``). The format (docs/experiments.md has a walk-through, ``examples/my_experiment.toml``
a complete file)::

    name = "my_experiment"          # the store's sweep name
    title = "..."                   # the report's heading
    figure = "table"                # report layout: table | gap | fig4 | ... | fig8
    metrics = ["makespan", ...]     # the columns the report aggregates
    methods = ["greedy", "sa"]      # gap blocks: the compared methods (their columns)
    [parameters]                    # values a command line may replace; "{name}" in any
    channel = "C=60,S=1,D=2"        # string of the file is the parameter's value

    [[block]]                       # one run kind over a grid, repeated as needed
    kind = "episode"                # a run kind (bench.experiments.runs.RUN_KINDS)
    seeds = [0, 1, 2]
    point = { scheme = "comm" }     # fixed labels of the block's points
    base = { instance = { preset = "paper" }, sim = { scheme = "comm" } }

    [[block.axis]]                  # a grid dimension: a value written at each path ...
    name = "K"
    values = [10, 30, 60]
    paths = ["instance.agents"]

    [[block.axis]]                  # ... or labelled partial configs merged into the run's
    name = "scheme"
    variants = { local = { sim = { scheme = "local" } }, comm = { sim = { scheme = "comm" } } }

    [[block.axis]]                  # ... or the instance files of a shipped set or a folder
    name = "instance"
    set = "small"                   # or folder = "my_instances" (beside this file)
    pick = 4                        # spread over the set (all when absent)
    reference = "optional"          # attach the set's reference entry: optional | required

    [[block]]                       # a block like an earlier one (its id = "..."): its kind,
    like = "grid"                   # base, grid, seeds and point, with base merged in, axes
    at = { K = [10, 60] }           # cut to these values, seeds and point replaced and added
    seeds = 20

Any value may be ``{ quick = A, full = B }``: ``--quick`` takes A, else B (a side left out
leaves the key out). ``sim`` tables are :class:`~sim.config.SimConfig` settings, validated
when the sweep is planned; instance ``file`` paths are taken from the file's folder first.
"""

from __future__ import annotations

import copy
import tomllib
from dataclasses import replace
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from bench.experiments.cases import ROOT, file_sha256, resolve_path
from bench.experiments.gap_sweep import compared_methods, gap_metrics
from bench.experiments.kinds import KIND_NAMES
from bench.experiments.plan import Axis, Block, Sweep, merge
from bench.references import load_references
from bench.registry import method
from instances.build_sets import SETS_DIR, instance_files
from instances.errors import InputError

NAMED_DIR = Path(__file__).with_name("named")
FIGURES = ("table", "gap", "fig4", "fig5", "fig6", "fig7", "fig8")
_STRICT = ConfigDict(extra="forbid", populate_by_name=True)


class AxisFile(BaseModel):
    """One ``[[block.axis]]``: exactly one of values + paths, variants, set or folder."""

    model_config = _STRICT

    name: str = Field(min_length=1, description="The axis's label in every point.")
    values: list[Any] | None = Field(None, min_length=1, description="The values, in order.")
    count: int | None = Field(None, alias="range", ge=1, description="Values 0 .. range - 1.")
    paths: list[str] = Field(default_factory=list, description="Where each value is written.")
    variants: dict[str, dict[str, Any]] | None = Field(
        None, min_length=1, description="Label -> partial config merged into the run's."
    )
    set: str | None = Field(None, description="A shipped instance set's name.")
    folder: str | None = Field(None, description="A folder of instance files.")
    pick: int | None = Field(None, ge=1, description="Files spread over the set (else all).")
    reference: Literal["optional", "required"] | None = Field(
        None, description="Attach the set's reference entry (required: referenced files only)."
    )

    def forms(self) -> list[str]:
        given = {"values": self.values, "range": self.count, "variants": self.variants}
        return [k for k, v in {**given, "set": self.set, "folder": self.folder}.items() if v]

    def grid(self) -> tuple[Any, ...]:
        return tuple(self.values) if self.values is not None else tuple(range(self.count or 0))


class BlockFile(BaseModel):
    """One ``[[block]]``; with ``like``, an earlier block's kind, base, grid, seeds and point,
    changed by this one's (``base`` merged in, ``axis`` added, ``at`` cutting axes to values,
    ``seeds`` and ``point`` replaced and added)."""

    model_config = _STRICT

    id: str | None = Field(None, min_length=1, description="A name other blocks are like.")
    like: str | None = Field(None, min_length=1, description="The id of an earlier block.")
    kind: str | None = Field(None, min_length=1, description="The run kind.")
    seeds: list[int] | None = Field(
        None, min_length=1, description="The seeds of every grid point (N: 0 .. N - 1)."
    )
    base: dict[str, Any] = Field(default_factory=dict, description="The runs' common config.")
    axis: list[AxisFile] = Field(default_factory=list, description="The grid, in order.")
    at: dict[str, list[Any]] = Field(default_factory=dict, description="Axes cut to values.")
    point: dict[str, Any] = Field(default_factory=dict, description="Fixed point labels.")

    @field_validator("seeds", mode="before")
    @classmethod
    def _seeds(cls, seeds: Any) -> Any:
        if isinstance(seeds, int) and not isinstance(seeds, bool):
            return list(range(seeds))
        return seeds

    @field_validator("seeds")
    @classmethod
    def _nonnegative(cls, seeds: list[int] | None) -> list[int] | None:
        if seeds is not None and any(s < 0 for s in seeds):
            raise ValueError("seeds must be >= 0")
        return seeds


class ExperimentFile(BaseModel):
    """A whole experiment file."""

    model_config = _STRICT

    name: str = Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.\-]*$", description="Sweep name.")
    title: str = Field("", description="The report's heading (default: the name).")
    description: str = Field("", description="One line for agvbench sweep --list.")
    figure: Literal["table", "gap", "fig4", "fig5", "fig6", "fig7", "fig8"] = "table"
    metrics: list[str] = Field(default_factory=list, description="The report's metrics.")
    methods: list[str] = Field(default_factory=list, description="Gap blocks' methods.")
    parameters: dict[str, Any] = Field(default_factory=dict, description="Replaceable values.")
    block: list[BlockFile] = Field(min_length=1, description="The blocks.")


# ---------------------------------------------------------------------- reading
def read_toml(path: Path) -> dict[str, Any]:
    """The TOML document at ``path`` (a bad one is one line naming it)."""
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"{path}: no such experiment file", field="--config") from None
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: cannot read it: {e}", field="--config") from None
    except tomllib.TOMLDecodeError as e:
        raise InputError(f"{path}: not valid TOML: {e}", field="--config") from None


def named_file(name: str) -> Path:
    return NAMED_DIR / f"{name}.toml"


def named_names() -> list[str]:
    """The shipped experiment files' names, in the order of ``order.txt``."""
    listed = (NAMED_DIR / "order.txt").read_text().split()
    return [n for n in listed if named_file(n).is_file()]


def header(path: Path) -> ExperimentFile:
    """The file validated (values still in their quick/full form)."""
    return _validated(resolve(read_toml(path), quick=False, params={}), path)


def load(
    path: Path,
    quick: bool = False,
    params: dict[str, Any] | None = None,
    methods: tuple[str, ...] | None = None,
) -> Sweep:
    """The sweep the file at ``path`` describes, in its quick or full version; ``params``
    replace the file's parameters of the same name, ``methods`` its compared methods."""
    doc = read_toml(path)
    declared = doc.get("parameters", {}) if isinstance(doc.get("parameters"), dict) else {}
    for key in params or {}:
        if key not in declared:
            raise InputError(f"{path.name} declares no parameter {key!r}", field=f"--{key}")
    values = {**declared, **(params or {})}
    spec = _validated(resolve(doc, quick, values), path)
    if methods is not None:
        spec = spec.model_copy(update={"methods": list(methods)})
    blocks = _blocks(spec, quick, path.parent)
    if not blocks:
        raise InputError(f"{path}: no block plans a run", field="block")
    return Sweep(
        name=spec.name,
        title=spec.title or spec.name,
        blocks=tuple(blocks),
        metrics=tuple(spec.metrics) or _gap_metrics(spec),
        figure=spec.figure,
        variant="quick" if quick else "full",
        methods=tuple(spec.methods),
    )


def _validated(doc: dict[str, Any], path: Path) -> ExperimentFile:
    try:
        return ExperimentFile.model_validate(doc)
    except ValidationError as e:
        err = e.errors()[0]
        where = ".".join(str(p) for p in err["loc"]) or "file"
        raise InputError(f"{path.name}: {err['msg']}", field=where) from None


def resolve(obj: Any, quick: bool, params: dict[str, Any]) -> Any:
    """``{quick = A, full = B}`` tables replaced by their side, ``"{name}"`` by parameters."""
    if isinstance(obj, dict):
        if obj and set(obj) <= {"quick", "full"}:
            return resolve(obj.get("quick" if quick else "full", _ABSENT), quick, params)
        out = {k: resolve(v, quick, params) for k, v in obj.items()}
        return {k: v for k, v in out.items() if v is not _ABSENT}
    if isinstance(obj, list):
        return [v for v in (resolve(x, quick, params) for x in obj) if v is not _ABSENT]
    if isinstance(obj, str) and "{" in obj:
        for key, value in params.items():
            if obj == f"{{{key}}}":
                return value
            obj = obj.replace(f"{{{key}}}", str(value))
    return obj


_ABSENT = object()  # the side of a {quick, full} table that was left out


# ---------------------------------------------------------------------- blocks
def _blocks(spec: ExperimentFile, quick: bool, here: Path) -> list[Block]:
    """The file's blocks in order (one whose set has no case, and those like it, left out)."""
    named: dict[str, Block | None] = {}
    out: list[Block] = []
    for i, b in enumerate(spec.block):
        if b.like is not None and b.like not in named:
            raise InputError(f"no earlier block has id {b.like!r}", field=f"block.{i}.like")
        block = _block(b, spec, quick, here, named.get(b.like) if b.like else None, i)
        if b.id is not None:
            named[b.id] = block
        if block is not None:
            out.append(block)
    return out


def _block(
    b: BlockFile, spec: ExperimentFile, quick: bool, here: Path, ref: Block | None, i: int
) -> Block | None:
    if b.like is not None and ref is None:
        return None  # like a block that planned nothing
    kind = b.kind or (ref.kind if ref else None)
    if kind is None or kind not in KIND_NAMES or (ref and b.kind and b.kind != ref.kind):
        known = ", ".join(sorted(KIND_NAMES))
        raise InputError(f"unknown run kind {kind!r}; known: {known}", field=f"block.{i}.kind")
    base = copy.deepcopy(ref.base) if ref else {}
    merge(base, _instance_files(b.base, here))
    if kind == "gap" and base.get("stage") in ("heuristic", "reference"):
        base.setdefault("methods", _compared(spec, quick))
    axes = list(ref.axes) if ref else []
    for j, a in enumerate(b.axis):
        axis = _axis(a, here, f"block.{i}.axis.{j}")
        if axis is None:
            return None  # a set without references planned no reference block
        axes.append(axis)
    for name, values in b.at.items():
        at = [k for k, a in enumerate(axes) if a.name == name]
        if not at or not values:
            raise InputError(f"no axis {name!r} to cut (or no values)", field=f"block.{i}.at")
        try:
            axes[at[0]] = replace(axes[at[0]], values=tuple(values))
        except ValueError as e:  # a label without a variant
            raise InputError(str(e), field=f"block.{i}.at.{name}") from None
    seeds = b.seeds or (list(ref.seeds) if ref else None)
    if not seeds:
        raise InputError("a block needs its seeds", field=f"block.{i}.seeds")
    point = {**(ref.point if ref else {}), **b.point}
    return Block(kind, base, tuple(axes), tuple(seeds), point)


def _axis(a: AxisFile, here: Path, field: str) -> Axis | None:
    forms = a.forms()
    if len(forms) != 1:
        raise InputError("give one of values, range, variants, set or folder", field=field)
    if forms[0] in ("set", "folder"):
        cases = set_cases(a, here)
        return Axis(a.name, tuple(cases), variants=cases) if cases else None
    if a.variants is not None:
        variants = {k: _instance_files(v, here) for k, v in a.variants.items()}
        return Axis(a.name, tuple(variants), variants=variants)
    if not a.paths:
        raise InputError("values need paths", field=f"{field}.paths")
    return Axis(a.name, a.grid(), paths=tuple(a.paths))


def _compared(spec: ExperimentFile, quick: bool) -> dict[str, dict[str, Any]]:
    if not spec.methods:
        raise InputError("a gap block needs the file's methods", field="methods")
    for m in spec.methods:
        method(m, "methods")
    return compared_methods(spec.methods, quick)


def _gap_metrics(spec: ExperimentFile) -> tuple[str, ...]:
    if spec.figure != "gap":
        raise InputError("list the metrics the report shows", field="metrics")
    return gap_metrics(tuple(spec.methods))


# ---------------------------------------------------------------------- instances
def file_spec(path: Path) -> dict[str, Any]:
    """An instance file's spec: its path (from the source tree when inside it) and hash."""
    path = path.resolve()
    shown = path.relative_to(ROOT) if path.is_relative_to(ROOT) else path
    return {"file": str(shown), "sha256": file_sha256(path)}


def _instance_files(config: dict[str, Any], here: Path) -> dict[str, Any]:
    """``config`` with an ``instance.file`` found (beside the experiment file first) and
    hashed, so that a changed instance file makes new runs."""
    inst = config.get("instance")
    if not isinstance(inst, dict) or "file" not in inst or "sha256" in inst:
        return config
    given = Path(str(inst["file"]))
    path = here / given if (here / given).is_file() else resolve_path(given)
    if not path.is_file():
        raise InputError(f"{inst['file']}: no such instance file", field="instance.file")
    return {**config, "instance": {**inst, **file_spec(path)}}


def set_cases(a: AxisFile, here: Path = ROOT) -> dict[str, dict[str, Any]]:
    """``{stem: {"instance": spec[, "reference": entry]}}`` of a set or folder axis."""
    folder = ROOT / "instances" / "sets" / a.set if a.set else here / str(a.folder)
    if not folder.is_dir():
        raise InputError(f"{folder}: no such instance folder", field=(a.set and "set") or "folder")
    files = instance_files(folder)
    refs = load_references(folder) if a.reference else {}
    if a.reference == "required":
        files = [p for p in files if p.stem in refs]
    elif not files:
        raise InputError(f"{folder}: no instance files", field="folder")
    if a.pick is not None:
        files = files[:: max(1, len(files) // a.pick)][: a.pick]
    keep = ("best_makespan", "lower_bound", "status")
    out: dict[str, dict[str, Any]] = {}
    for p in files:
        case: dict[str, Any] = {"instance": file_spec(p)}
        if p.stem in refs:
            case["reference"] = {k: refs[p.stem][k] for k in keep}
        out[p.stem] = case
    return out


def reference_cases(set_name: str, quick: bool) -> dict[str, dict[str, Any]]:
    """``{instance: {"instance": spec, "reference": entry}}`` for the referenced instances of a
    shipped set ({} when it has no reference file): the cases of gap.toml's reference blocks.
    The entry's best makespan, bound and status are part of the run's config: an improved
    reference file makes new runs."""
    if not (SETS_DIR / set_name).is_dir():
        return {}
    pick = 4 if quick else None
    axis = {"name": "instance", "set": set_name, "pick": pick, "reference": "required"}
    return set_cases(AxisFile.model_validate(axis))
