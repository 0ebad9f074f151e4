"""The verdicts under the sensitivity sweep (:mod:`bench.experiments.sensitivity`): every row
judged again on each setting's runs, with the same judges as the default physics."""

from __future__ import annotations

from collections.abc import Callable

import pandas as pd

from bench.report.aggregate import SweepData, select, values
from bench.report.paired import NOT_RUN
from bench.report.tables import md_table, status_line
from bench.report.verdicts import Outcome

Outcomes = dict[str, Outcome | None]
JudgeAll = Callable[[dict[str, pd.DataFrame]], Outcomes]
_LABELS = ("figure", "setting")


def setting_frames(runs: pd.DataFrame, setting: str) -> dict[str, pd.DataFrame]:
    """One setting's runs as the figure sweeps' own (figure name -> runs, labels dropped)."""
    sub = select(runs, setting=setting)
    return {
        str(f): select(sub, figure=f).drop(columns=list(_LABELS)) for f in values(sub, "figure")
    }


def sensitivity_outcomes(d: SweepData, judge_all: JudgeAll) -> dict[str, Outcomes]:
    """Setting -> every row's outcome on that setting's runs."""
    if not len(d.runs) or "setting" not in d.runs:
        return {}
    return {str(s): judge_all(setting_frames(d.runs, str(s))) for s in values(d.runs, "setting")}


def verdict_range(row: str, default: str, sens: dict[str, Outcomes] | None) -> str:
    """Whether the row's verdict holds over every setting, or where it flips."""
    if not sens:
        return "- (sensitivity sweep not in the store)"
    got = {s: _verdict(o.get(row)) for s, o in sens.items()}
    ran = {s: v for s, v in got.items() if v != NOT_RUN}
    if not ran:
        return "- (its points are not in the sensitivity sweep)"
    flips = {s: v for s, v in ran.items() if v != default}
    if not flips:
        return f"holds at {len(ran)} of {len(ran)} settings"
    by: dict[str, list[str]] = {}
    for s, v in flips.items():
        by.setdefault(v, []).append(s)
    where = "; ".join(f"{v} at {', '.join(ss)}" for v, ss in by.items())
    return f"flips at {len(flips)} of {len(ran)}: {where}"


def _verdict(out: Outcome | None) -> str:
    return out.verdict if out is not None else NOT_RUN


def sensitivity_markdown(d: SweepData, sens: dict[str, Outcomes], figures: dict[str, str]) -> str:
    """A row per claim, a column per setting: the verdicts (``figures``: row -> its label)."""
    settings = list(sens)
    rows = [[figures[r], *[_verdict(sens[s].get(r)) for s in settings]] for r in figures]
    return "\n".join(
        [
            f"### {d.sweep.title} ({d.sweep.variant})",
            "",
            status_line(d) + ". A cell is the row's verdict on that setting's runs, judged by "
            "the same paired tests as the default physics (fewer seeds, so more often "
            "unresolved; 'not run': the sweep has no runs for that row).",
            "",
            md_table(["claim", *settings], rows),
        ]
    )
