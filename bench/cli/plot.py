"""``agvbench plot-plan``: a plan drawn as a Gantt chart (bench/report/gantt.py)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from bench.cli.common import PLOT_SUFFIXES, check_output, one_line_errors, wrote
from bench.report.gantt import draw_gantt
from instances.errors import InputError
from instances.evaluate import evaluate
from instances.io import load_instance, read_plan_file


def plot_plan_cmd(
    instance: Annotated[Path, typer.Argument(help="Instance file.")],
    plan: Annotated[Path, typer.Argument(help="Plan file (agvbench solve -o, a .best.plan.json).")],
    output: Annotated[
        Path, typer.Option("-o", "--output", help="Image to write: .png, .pdf or .svg.")
    ] = Path("gantt.png"),
    title: Annotated[str | None, typer.Option(help="Title (default: the instance name).")] = None,
) -> int:
    """Draw a plan as a Gantt chart: one row per AGV and one per station.

    AGV rows show empty travel, loaded travel, waiting at the pickup and resupply visits;
    station rows show processing; deadline ticks and red tardiness strips mark late tasks.
    The times are the evaluator's (agvbench evaluate). Exits 1 when the plan is infeasible
    (the chart is still written: it shows where).
    """
    check_output(output, "--output", PLOT_SUFFIXES)
    inst = load_instance(instance)
    sched = evaluate(inst, read_plan_file(plan, inst).plan)

    try:
        draw_gantt(inst, sched, output, title)
    except ValueError as e:  # matplotlib: an image too large to draw
        raise InputError(str(e), field="--output") from None
    verdict = "feasible" if sched.feasible else "INFEASIBLE plan"
    wrote(output, f"Gantt chart, {verdict}")
    return 0 if sched.feasible else 1


def register(app: typer.Typer) -> None:
    """Add ``plot-plan``."""
    app.command("plot-plan")(one_line_errors(plot_plan_cmd))
