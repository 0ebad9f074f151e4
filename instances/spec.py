"""The one ``key=value[,key=value...]`` parser (channel specs, ``gen:PRESET,...`` instance
arguments): items split on commas, blanks skipped, key and value stripped."""

from __future__ import annotations

from instances.errors import InputError


def parse_pairs(text: str, field: str | None = None) -> list[tuple[str, str]]:
    """``"C=60, S=2"`` -> ``[("C", "60"), ("S", "2")]`` in order (repeats kept: the caller
    decides). An item without ``=`` or without a value raises :class:`InputError` naming it
    (as ``field`` if given, else by its key)."""
    pairs: list[tuple[str, str]] = []
    for raw in text.split(","):
        item = raw.strip()
        if not item:
            continue
        key, eq, value = item.partition("=")
        key, value = key.strip(), value.strip()
        if not eq or not key or not value:
            raise InputError(f"expected key=value, got {item!r}", field=field or key or item)
        pairs.append((key, value))
    return pairs
