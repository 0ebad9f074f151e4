"""Errors that reach a user as one line on stderr and exit code 2."""

from __future__ import annotations


class InputError(ValueError):
    """Bad input from a user: a file, a flag or a parameter.

    ``field`` names the offending field (dotted path, e.g. ``batches[0].lines[1].t_p``) so
    the one-line message tells the user exactly where to look.
    """

    def __init__(self, message: str, field: str | None = None, source: str | None = None):
        self.field = field
        self.source = source
        super().__init__(message)

    def one_line(self) -> str:
        parts = [p for p in (self.source, self.field) if p]
        where = ": ".join(parts)
        text = str(self).replace("\n", " ")
        return f"{where}: {text}" if where else text


class InfeasiblePlanError(ValueError):
    """A plan that cannot be executed (deadlock, stock violation); the message names why."""


def require(cond: bool, field_name: str, message: str) -> None:
    """Raise :class:`InputError` on ``field_name`` unless ``cond``."""
    if not cond:
        raise InputError(message, field=field_name)
