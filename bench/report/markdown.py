"""Markdown cells and tables shared by every report table (below tables and gaps)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import pandas as pd


def md_table(head: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A GitHub markdown table (``DataFrame.to_markdown``); cells are written as given."""
    frame = pd.DataFrame([[str(c) for c in r] for r in rows], columns=list(head))
    return str(frame.to_markdown(index=False, disable_numparse=True))


def cell(v: Any) -> str:
    """A point label as text: floats in ``%g``, NaN as a dash."""
    if isinstance(v, float):
        return "-" if math.isnan(v) else f"{v:g}"
    return str(v)


def fmt(mean: float, ci: float, n: int) -> str:
    """``mean ± ci`` with digits by magnitude; a dash without values."""
    if n == 0 or (isinstance(mean, float) and math.isnan(mean)):
        return "-"
    if float(mean).is_integer() and ci == 0:
        return f"{mean:.0f}"
    digits = 0 if abs(mean) >= 100 else 2 if abs(mean) >= 1 else 4
    text = f"{mean:.{digits}f}"
    return f"{text} ± {ci:.{digits}f}" if n > 1 and ci > 0 else text
