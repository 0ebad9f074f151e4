"""CLI options generated from pydantic models: the models are the one source of a command's
configuration, its flags, their help (the fields' descriptions) and ranges (their bounds).

A command lists its models as :class:`Section` s; every field is a flag spelled by its dotted
path (``--planner.radius``, ``--floor.kappa-star``), a field of a part that the model also
takes flat (``SimConfig(radius=3)``) by its name too (``--radius``). The same path is the
field's key in a ``--config FILE`` (``[planner]`` ``radius = 3``): :func:`model_command`
adds ``--config``, reads the file (:mod:`bench.config_file`), lays the given flags over it
and hands the command the merged tree. A field whose ``json_schema_extra`` says
``deprecated`` still works, with one line on stderr naming its replacement.
"""

from __future__ import annotations

import functools
import inspect
import sys
import types
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal, TypeVar

import typer
from pydantic import BaseModel
from pydantic.fields import FieldInfo

from bench import config_file
from bench.cli.limits import FLAG_RANGES, MODEL_RANGES, Range
from instances.errors import InputError
from instances.spec import parse_pairs

F = TypeVar("F", bound=Callable[..., Any])


@dataclass(frozen=True)
class Section:
    """The fields of ``model`` at ``prefix`` of the config tree (``""``: the top level);
    ``flat``: the parts whose fields the model also takes by their bare name."""

    model: type[BaseModel]
    prefix: str = ""
    flat: tuple[str, ...] = ()
    #: dotted path -> what to give instead (the flag still works, with a note)
    deprecated: Mapping[str, str] = field(default_factory=dict)
    #: dotted path of a nested model given whole as text -> its parser (text -> its fields)
    parse: Mapping[str, Callable[[str], dict[str, Any]]] = field(default_factory=dict)
    defaults: bool = True  # show the model's defaults (not when another source sets them)


@dataclass(frozen=True)
class Leaf:
    """One flag: the field at ``path`` of the tree."""

    path: str
    info: FieldInfo
    kind: Any  # the field's type, ``None`` stripped
    flags: tuple[str, ...]
    deprecated: str = ""  # what to give instead
    parse: Callable[[str], dict[str, Any]] | None = None  # a nested model given as text
    show_default: bool = True

    @property
    def param(self) -> str:
        return "cfg__" + self.path.replace(".", "__")


def _extra(info: FieldInfo) -> dict[str, Any]:
    extra = info.json_schema_extra
    return extra if isinstance(extra, dict) else {}


def _bare(annotation: Any) -> Any:
    """``X`` of ``X | None``."""
    args = typing.get_args(annotation)
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        rest = [a for a in args if a is not type(None)]
        return rest[0] if len(rest) == 1 else annotation
    return annotation


def _model(kind: Any) -> type[BaseModel] | None:
    """The pydantic model ``kind`` is, or holds among its union members."""
    for t in (kind, *typing.get_args(kind)):
        if inspect.isclass(t) and issubclass(t, BaseModel):
            return t
    return None


def _flag(path: str) -> str:
    return "--" + path.replace("_", "-")


def leaves(section: Section) -> list[Leaf]:
    """Every flag of ``section``: its fields, nested models' fields by their dotted path."""
    out: list[Leaf] = []

    def walk(model: type[BaseModel], prefix: str, part: str | None) -> None:
        for name, info in model.model_fields.items():
            path = f"{prefix}{name}"
            extra = _extra(info)
            old = section.deprecated.get(path, str(extra.get("deprecated", "")))
            kind = _bare(info.annotation)
            sub = _model(kind)
            if sub is not None:
                if path in section.parse:
                    out.append(Leaf(path, info, str, (_flag(path),), old, section.parse[path]))
                walk(sub, path + ".", name if not prefix else None)
                continue
            flags = [_flag(path)]
            if part in section.flat or "cli" in extra:
                flags.append(_flag(str(extra.get("cli", name))))
            flags_ = tuple(dict.fromkeys(flags))
            out.append(Leaf(path, info, kind, flags_, old, show_default=section.defaults))

    walk(section.model, f"{section.prefix}." if section.prefix else "", None)
    return out


def _cli_type(leaf: Leaf) -> Any:
    """What the option reads: numbers and text as is, a mapping as repeated KEY=VALUE."""
    kind = leaf.kind
    if kind in (int, float, bool):
        return kind
    if typing.get_origin(kind) is dict or kind is dict:
        return list[str]
    return str


def _help(leaf: Leaf) -> str:
    info = leaf.info
    text = (info.description or "").strip()
    if typing.get_origin(leaf.kind) is Literal:
        text += f" One of: {', '.join(map(str, typing.get_args(leaf.kind)))}."
    if _cli_type(leaf) == list[str]:
        text += " KEY=VALUE, repeatable (or key=value,key=value)."
    if typing.get_origin(leaf.kind) is tuple:
        text += " Given as LO:HI (or N)."
    if leaf.deprecated:
        text = f"(deprecated: {leaf.deprecated}) {text}"
    default = info.get_default(call_default_factory=True)
    shown = leaf.show_default and leaf.parse is None and not isinstance(default, BaseModel)
    if shown and default not in ({}, None, ()):
        text += f" (default: {default})"
    return text


def _range(leaf: Leaf) -> Range | None:
    """The field's ``ge``/``gt`` and ``le`` bounds (a bound it lacks: the shared flag's)."""
    lo, hi, open_lo = None, None, False
    for m in leaf.info.metadata:
        if getattr(m, "ge", None) is not None:
            lo = m.ge
        if getattr(m, "gt", None) is not None:
            lo, open_lo = m.gt, True
        if getattr(m, "le", None) is not None:
            hi = m.le
    shared = next((FLAG_RANGES[f] for f in reversed(leaf.flags) if f in FLAG_RANGES), None)
    shared = shared or FLAG_RANGES.get("--" + leaf.path.rpartition(".")[2].replace("_", "-"))
    if lo is None or hi is None:
        if shared is None:
            return None
        lo = shared.lo if lo is None else lo
        hi = shared.hi if hi is None else hi
    return Range(lo, hi, open_lo)


def _switch(flag: str) -> str:
    """``--planner.count-self`` -> ``--planner.count-self/--planner.no-count-self``."""
    head, dot, name = flag.removeprefix("--").rpartition(".")
    return f"{flag}/--{head}{dot}no-{name}"


def _parameter(leaf: Leaf) -> inspect.Parameter:
    kind = _cli_type(leaf)
    flags = tuple(map(_switch, leaf.flags)) if kind is bool else leaf.flags
    option = typer.Option(*flags, help=_help(leaf), show_default=False)
    return inspect.Parameter(
        leaf.param,
        inspect.Parameter.KEYWORD_ONLY,
        default=None,
        annotation=Annotated[kind | None, option],
    )


def _value(leaf: Leaf, value: Any) -> Any:
    """The tree's value of a given option: KEY=VALUE items as a table of typed values."""
    if leaf.parse is not None:
        return leaf.parse(value)
    if _cli_type(leaf) == list[str]:
        out: dict[str, Any] = {}
        for item in value:
            for key, text in parse_pairs(item, field=leaf.flags[-1]):
                out[key] = config_file.parse_value(text)
        return out
    return value


def note(message: str) -> None:
    """A one-line deprecation note on stderr (the result on stdout is unchanged)."""
    print(f"note: {message}", file=sys.stderr)


def deprecation(old: str, new: str) -> None:
    note(f"{old} is deprecated and goes in the next release: {new}")


CONFIG_HELP = (
    "A TOML file (YAML with PyYAML) giving any of the options below by their dotted path "
    "(radius = 3 in the table planner for --planner.radius 3); flags given override it."
)


@dataclass(frozen=True)
class OldFlag:
    """A flag of an earlier release that sets the field at ``path`` (one more release, with
    a note): with a value (typed as TOML reads it), or a switch setting ``value``."""

    flag: str
    path: str
    new: str  # what to give instead
    switch: bool = False
    value: Any = None

    @property
    def param(self) -> str:
        return "old__" + self.flag.removeprefix("--").replace("-", "_")

    def parameter(self) -> inspect.Parameter:
        help = f"(deprecated: {self.new})"
        kind: Any = bool if self.switch else str | None
        default = False if self.switch else None
        return inspect.Parameter(
            self.param,
            inspect.Parameter.KEYWORD_ONLY,
            default=default,
            annotation=Annotated[kind, typer.Option(self.flag, help=help, show_default=False)],
        )


def model_command(
    command: str,
    *sections: Section,
    old: tuple[OldFlag, ...] = (),
    file_flag: str = "--config",
    file_help: str = CONFIG_HELP,
) -> Callable[[F], F]:
    """Give ``fn`` (a command whose last parameter is ``tree: dict``) a ``--config`` option and
    a flag per field of ``sections`` (and the ``old`` spellings); ``fn`` gets the file's tree
    with the given flags over it (dotted paths nested). The fields' bounds become the flags'
    documented ranges. A command whose ``--config`` means another file (``sweep``'s
    experiment file) names this one's flag ``file_flag``."""
    file_param = file_flag.removeprefix("--").replace("-", "_")
    all_leaves = [leaf for s in sections for leaf in leaves(s)]
    bounds = MODEL_RANGES.setdefault(command, {})
    for leaf in all_leaves:
        r = _range(leaf) if leaf.kind in (int, float) else None
        if r is not None:
            bounds[max(leaf.flags, key=len)] = r

    def wrap(fn: F) -> F:
        hints = typing.get_type_hints(fn, include_extras=True)
        fixed = [
            p.replace(annotation=hints.get(p.name, p.annotation))
            for p in inspect.signature(fn).parameters.values()
            if p.name != "tree"
        ]
        config = inspect.Parameter(
            file_param,
            inspect.Parameter.KEYWORD_ONLY,
            default=None,
            annotation=Annotated[Path | None, typer.Option(file_flag, help=file_help)],
        )
        params = [
            *fixed,
            config,
            *(_parameter(leaf) for leaf in all_leaves),
            *(o.parameter() for o in old),
        ]

        @functools.wraps(fn)
        def run(**kw: Any) -> Any:
            path = kw.pop(file_param)
            tree = config_tree(path, all_leaves)
            given: dict[str, Any] = {}
            for leaf in all_leaves:
                value = kw.pop(leaf.param, None)
                if value is not None and value != []:
                    if leaf.deprecated:
                        deprecation(leaf.flags[-1], leaf.deprecated)
                    given[leaf.path] = _value(leaf, value)
            for o in old:
                value = kw.pop(o.param)
                if value not in (None, False):
                    deprecation(o.flag, o.new)
                    text = o.value if o.switch else config_file.parse_value(value)
                    given[o.path] = text
            flags = config_file.nest(given)
            try:
                return fn(**kw, tree=config_file.merge(tree, flags))
            except InputError as e:  # a flag names itself, a key of the file the file
                flag = _flag_of(e.field, all_leaves, given)
                if flag is not None and not e.source:
                    e.field = flag
                    raise
                only_file = {k: v for k, v in config_file.flatten(tree).items() if k not in given}
                raise config_file.from_file(e, path, config_file.nest(only_file)) from None

        del run.__wrapped__  # typer reads the new signature
        run.__signature__ = inspect.Signature(params)  # type: ignore[attr-defined]
        run.__annotations__ = {p.name: p.annotation for p in params}
        return typing.cast(F, run)

    return wrap


def _flag_of(field: str | None, all_leaves: list[Leaf], given: Mapping[str, Any]) -> str | None:
    """The flag that gave ``field`` (``--radius``; ``--param bias`` for ``params.bias``)."""
    for leaf in all_leaves:
        if leaf.path not in given or not field:
            continue
        if field in (leaf.path, leaf.path.rpartition(".")[2]):
            return leaf.flags[-1]
        if field.startswith(leaf.path + ".") and isinstance(given[leaf.path], dict):
            key = field.removeprefix(leaf.path + ".")
            if key in given[leaf.path]:
                return f"{leaf.flags[-1]} {key}"
    return None


def config_tree(path: Path | None, all_leaves: list[Leaf]) -> dict[str, Any]:
    """The tree of ``--config`` (empty without one): a deprecated key gets its note, a
    nested model given as text is parsed."""
    if path is None:
        return {}
    tree = config_file.load(path)
    flat = config_file.flatten(tree)
    for leaf in all_leaves:
        given = [k for k in flat if k == leaf.path or _flag(k) in leaf.flags]
        if leaf.deprecated and given:
            deprecation(f"{path}: {given[0]}", leaf.deprecated)
        if leaf.parse is not None and isinstance(flat.get(leaf.path), str):
            config_file.set_path(tree, leaf.path, leaf.parse(flat[leaf.path]))
    return tree


def check_keys(tree: Mapping[str, Any], allowed: set[str], source: str) -> None:
    """Top-level keys of ``tree`` must be ``allowed`` (a misspelt section names itself)."""
    for key in tree:
        if key not in allowed:
            raise InputError(
                f"unknown key {key!r} (known: {', '.join(sorted(allowed))})", source=source
            )
