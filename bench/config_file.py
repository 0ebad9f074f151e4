"""Configuration files and command-line overrides: one tree of plain values, validated by
the pydantic models that own the fields.

A config file is TOML (``.toml``; ``.yaml``/``.yml`` too when PyYAML is installed) whose
key paths are the command's flags: ``--planner.radius 3`` is ``radius = 3`` in the table
``[planner]``. :func:`load` reads a file into a nested dict, :func:`nest` turns dotted
overrides (``{"planner.radius": 3}``) into one, :func:`merge` lays the overrides over the
file, and :func:`validate` builds a model from the result with every error one line naming
the file and the dotted key. :func:`parse_value` types a ``key=value`` text the way TOML
would (``3``, ``0.5``, ``true``, ``"text"``; anything else stays text).
"""

from __future__ import annotations

import re
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ValidationError

from instances.errors import InputError

M = TypeVar("M", bound=BaseModel)

SUFFIXES = (".toml", ".yaml", ".yml")
MAX_BYTES = 16 * 2**20  # a config file is hand-written: 16 MiB is far past any


def load(path: Path | str, field: str = "--config") -> dict[str, Any]:
    """The nested dict of the TOML or YAML file ``path``; an unreadable or malformed file,
    or one whose top level is not a table, is an :class:`InputError` naming it."""
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in SUFFIXES:
        raise InputError(f"{p.name}: a config file ends in {' or '.join(SUFFIXES)}", field=field)
    if not p.is_file():
        raise InputError(f"{p}: {'not a file' if p.exists() else 'no such file'}", field=field)
    if p.stat().st_size > MAX_BYTES:
        raise InputError(f"{p}: larger than {MAX_BYTES // 2**20} MiB", field=field)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"{p}: cannot be read: {e}", field=field) from None
    tree = _parse_toml(text, p, field) if suffix == ".toml" else _parse_yaml(text, p, field)
    if not isinstance(tree, dict):
        raise InputError(f"{p}: the top level must be a table of keys", field=field)
    return tree


def _parse_toml(text: str, p: Path, field: str) -> Any:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise InputError(f"{p}: {e}", field=field) from None


def _parse_yaml(text: str, p: Path, field: str) -> Any:
    try:
        import yaml  # optional: only for a YAML config
    except ImportError:
        raise InputError(f"{p}: YAML needs PyYAML (pip install pyyaml)", field=field) from None
    try:
        tree = yaml.safe_load(text)
    except yaml.YAMLError as e:
        first = str(e).replace("\n", " ")
        raise InputError(f"{p}: {first}", field=field) from None
    return {} if tree is None else tree


def parse_value(text: str) -> Any:
    """``"3"`` -> 3, ``"0.5"`` -> 0.5, ``"true"`` -> True, ``'"x"'`` -> "x", ``"[1, 2]"`` ->
    [1, 2]: a TOML value; anything TOML does not read (``comm``, ``a.npz``) stays text."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except (tomllib.TOMLDecodeError, KeyError):
        return text


def nest(flat: Mapping[str, Any]) -> dict[str, Any]:
    """``{"planner.radius": 3, "seed": 1}`` -> ``{"planner": {"radius": 3}, "seed": 1}``."""
    out: dict[str, Any] = {}
    for path, value in flat.items():
        set_path(out, path, value)
    return out


def set_path(tree: dict[str, Any], path: str, value: Any) -> None:
    """Set the dotted ``path`` of ``tree`` to ``value`` (tables made as needed); a path
    through a value that is not a table is an :class:`InputError`."""
    *parents, leaf = path.split(".")
    node = tree
    for i, key in enumerate(parents):
        child = node.setdefault(key, {})
        if not isinstance(child, dict):
            raise InputError(f"{'.'.join(parents[: i + 1])} is a value, not a table", field=path)
        node = child
    node[leaf] = value


def flatten(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """The inverse of :func:`nest`: every leaf (a value that is not a table) by its path."""
    out: dict[str, Any] = {}
    for key, value in tree.items():
        path = f"{prefix}{key}"
        if isinstance(value, Mapping) and value:
            out.update(flatten(value, path + "."))
        else:
            out[path] = value
    return out


def merge(base: Mapping[str, Any], override: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` with ``override`` laid over it: tables merge key by key, any other value of
    ``override`` replaces ``base``'s (the command line over the file)."""
    out = dict(base)
    for key, value in override.items():
        old = out.get(key)
        both = isinstance(old, Mapping) and isinstance(value, Mapping)
        out[key] = merge(old, value) if both else value  # type: ignore[arg-type]
    return out


def where(exc: ValidationError) -> tuple[str, str]:
    """The first error of ``exc``: its dotted key (``planner.radius``, ``seeds[2]``) and
    message."""
    e = exc.errors()[0]
    loc = ".".join(str(p) if not isinstance(p, int) else f"[{p}]" for p in e["loc"])
    return loc.replace(".[", "["), e["msg"].replace("\n", " ").removeprefix("Value error, ")


def one_line(exc: ValidationError, source: str | None = None) -> str:
    """The first error of ``exc`` as ``source: dotted.key: message``."""
    loc, msg = where(exc)
    return ": ".join(x for x in (source, loc or None, msg) if x)


def validate(model: type[M], tree: Mapping[str, Any], source: str | None = None) -> M:
    """``model(**tree)``; an error is one :class:`InputError` naming ``source`` (the file)
    and the dotted key as its field."""
    try:
        return model(**tree)
    except ValidationError as e:
        loc, msg = where(e)
        named = re.fullmatch(r"([a-z_]+): (.*)", msg) if not loc else None
        if named:  # a model validator's "field: message"
            loc, msg = named.groups()
        raise InputError(msg, field=loc or None, source=source) from None
    except InputError as e:  # a model that raises its own (SAParams, ChannelConfig)
        if source and not e.source:
            e.source = source
        raise


def from_file(e: InputError, file: Path | str | None, tree: Mapping[str, Any]) -> InputError:
    """``e`` naming ``file`` as its source when its key came from the file's ``tree`` (and
    not from a flag that overrode it)."""
    if file is None or e.source or not e.field:
        return e
    keys = flatten(tree)
    if any(
        e.field == k or e.field.startswith(k + ".") or k.startswith(e.field + ".") for k in keys
    ):
        e.source = str(file)
    return e
