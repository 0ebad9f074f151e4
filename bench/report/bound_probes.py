"""Where the unproven reference entries of a set lose their gap (docs/results/bounds.md).

    agvbench table bound-probes --sets paper

One row per ``bound_probe`` run (:mod:`bench.experiments.bound_probe` says what it measures;
:func:`bench.experiments.table_sweeps.bound_probe_sweep` plans them), read back from the store.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from bench.report.stored import StoredRun
from bench.report.tables import md_table

HEAD = (
    "instance",
    "K",
    "best",
    "a-priori bound",
    "plan travel / K",
    "route LP / K",
    "travel over LP",
    "relaxation",
    "largest window excess [a, b]",
    "windows",
)


def probe_row(m: dict[str, Any]) -> list[Any]:
    """The table's row of one probe's metrics."""
    k, trav, lp = m["n_agents"], m["travel"], m["route_total"]
    row: list[Any] = [m["instance"], k, m["best"], m["lower_bound"], f"{trav / k:.1f}"]
    row += ["-", "-"] if lp is None else [f"{lp / k:.1f}", f"{trav / lp - 1:.1%}"]
    if m.get("relax_bound") is None:
        return [*row, "-", "-", "-"]
    name = f"{m['relax_bound']} ({m['relax_status'].lower()})"
    if m.get("route_binds"):
        return [*row, name, "route LP binds", "-"]
    if m.get("excess") is None:
        return [*row, name, "-", "-"]
    cut = f"{m['excess']:+.1f} [{m['window_start']}, {m['window_end']}]"
    return [*row, name, cut, f"{m['windows']}{'' if m['complete'] else ' (cut short)'}"]


def bound_probe_table(runs: Sequence[StoredRun]) -> str:
    """The markdown table of the probed entries, in the sweep's order."""
    return md_table(HEAD, [probe_row(r.metrics) for r in runs])
