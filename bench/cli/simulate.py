"""``agvbench simulate``: one episode of the floor simulator under a navigation scheme.

INSTANCE is an instance file, or ``gen:PRESET[,key=value...]`` to generate one in memory
(e.g. ``gen:paper,agents=40,seed=1``). Every field of :class:`sim.config.SimConfig` is a
flag (``--planner.radius``, or ``--radius``) and a key of ``--config FILE``, generated from
the model (bench.cli.model_options) with its description, default and bounds.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Annotated, Any

import typer
from pydantic import BaseModel, ConfigDict, Field, ValidationError
from rich.table import Table

from bench import compose  # compose.simulate: a test replaces it to see it is not reached
from bench.cli.common import (
    check_output,
    console,
    emit_json,
    fail,
    one_line_errors,
    pydantic_one_line,
    wrote,
)
from bench.cli.instances import build_config
from bench.cli.model_options import Section, deprecation, model_command
from bench.cli.watchdog import (
    BACKSTOP_GRACE_S,
    Backstop,
    command_age,
    exit_margin,
    is_program,
)
from bench.config_file import flatten, merge, validate
from bench.registry import SCHEMES, channel_model, online_method
from instances.errors import InputError
from instances.generate import generate
from instances.io import load_instance, load_plan
from instances.limits import INT64_MAX, is_ascii_int
from instances.model import Instance
from instances.spec import parse_pairs
from instances.writers import atomic_path
from sim.animate import animate_episode
from sim.channel_config import parse_channel_spec
from sim.config import PARTS, SCHEME_READINGS, SimConfig, uses_channel


def load_instance_arg(spec: str) -> Instance:
    """An instance file, or ``gen:PRESET[,key=value...]`` generated in memory."""
    if spec.startswith("gen:"):
        preset, *pairs = spec[4:].split(",")
        if preset not in ("paper", "small"):
            raise InputError(f"unknown preset {preset!r} (paper or small)", field="INSTANCE")
        kw: dict[str, Any] = {
            key: int(val) if is_ascii_int(val.lstrip("-")) else val
            for key, val in parse_pairs(",".join(pairs), field="INSTANCE")
        }
        try:  # the generate command's own checks (sizes, task limit), then the generator
            return generate(build_config(preset, kw))
        except ValidationError as e:
            raise InputError(pydantic_one_line(e), field="INSTANCE") from None

    return load_instance(spec)


def register(app: typer.Typer) -> None:
    """Add ``simulate`` to the main app."""
    app.command(name="simulate")(one_line_errors(simulate_cmd))


class Episode(BaseModel):
    """What identifies an episode besides its config: the seed (a config file's ``seed``)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    seed: int = Field(
        0, ge=0, le=INT64_MAX, description="Episode seed (assigner, channel, recovery jitter)."
    )


def _channel_fields(spec: str) -> dict[str, Any]:
    """``--channel C=..,S=..`` (or ``channel = "..."`` in a file) as the channel's fields."""
    return parse_channel_spec(spec).model_dump(exclude_unset=True)


TRACE_NOTE = "give --channel model=file,path=FILE"
SECTIONS = (
    Section(Episode),
    Section(
        SimConfig,
        flat=tuple(PARTS),
        deprecated={f"channel.{k}": f"give --{k.replace('_', '-')}" for k in SCHEME_READINGS},
        parse={"channel": _channel_fields},
    ),
)


@model_command("simulate", *SECTIONS)
def simulate_cmd(
    instance: Annotated[str, typer.Argument(help="Instance file, or gen:PRESET[,key=value...].")],
    plan: Annotated[
        Path | None, typer.Option(help="Plan file (agvbench solve) replayed instead of MRTA.")
    ] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print the metrics as JSON.")] = False,
    events: Annotated[
        Path | None, typer.Option(help="Write the event log as JSON lines to this file.")
    ] = None,
    animate: Annotated[
        Path | None, typer.Option(help="Write an animated GIF of the floor to this file.")
    ] = None,
    animate_every: Annotated[int, typer.Option(help="Draw one frame every N slots.")] = 1,
    time_limit: Annotated[
        float | None,
        typer.Option(
            help="Wall-clock safety cap of the command (s), its start-up included: the episode "
            "stops at the first slot past it (less a margin for the output) and is failed, "
            "saying so; a batch release's assignment call in progress is not interrupted."
        ),
    ] = None,
    allow_failed: Annotated[
        bool,
        typer.Option(
            "--allow-failed",
            help="Exit 0 even when the episode fails (slot cap reached before every task "
            "was delivered); by default a failed episode exits 1.",
        ),
    ] = False,
    trace: Annotated[
        Path | None,
        typer.Option(help=f"(deprecated: {TRACE_NOTE}) Reception trace file (.npz or .csv)."),
    ] = None,
    *,
    tree: dict[str, Any],
) -> None:
    """Run one episode and print its metrics (makespan, collisions, congestion, ...).

    Exits 1 when the episode fails (the slot cap is reached before every task is delivered),
    with one line on stderr saying so; ``--allow-failed`` keeps exit 0 (``"failed"`` is in
    the metrics either way).
    """
    metrics = _run(
        instance, plan, json_out, events, animate, animate_every, time_limit, trace, tree
    )
    if metrics["failed"]:
        reason = metrics.get("stop_reason") or f"slot cap {metrics['slots']} reached"
        print(
            f"{'note' if allow_failed else 'error'}: episode failed: {reason} "
            f"with {metrics['tasks_done']} of {metrics['n_tasks']} tasks delivered",
            file=sys.stderr,
        )
        if not allow_failed:
            raise SystemExit(1)


def _run(
    instance: str,
    plan: Path | None,
    json_out: bool,
    events: Path | None,
    animate: Path | None,
    animate_every: int,
    time_limit: float | None,
    trace: Path | None,
    tree: dict[str, Any],
) -> dict[str, Any]:
    inputs = tuple(p for p in (instance, plan, trace) if p is not None)
    check_output(events, "--events", inputs=inputs)
    check_output(animate, "--animate", (".gif",), inputs=inputs)
    if trace is not None:
        deprecation("--trace", TRACE_NOTE)
        tree = _trace_as_channel(tree, trace)
    seed = validate(Episode, {"seed": tree.pop("seed", 0)}).seed
    if events is not None or animate is not None:
        tree = merge(tree, {"floor": {"record_events": True}})
    cfg = validate(SimConfig, tree)
    _check(cfg, plan)
    inst = load_instance_arg(instance)
    the_plan = _plan(inst, plan)

    backstop = _backstop(time_limit)
    res = compose.simulate(
        inst,
        cfg,
        seed,
        plan=the_plan,
        time_limit=time_limit,
        progress=_progress,
        started=None if time_limit is None else _cap_start(time_limit),
    )
    if backstop is not None:
        backstop.claim()
    if events is not None:
        _write_events(events, res.events or [], res.metrics)
        wrote(events, "event log, JSON lines")
    if animate is not None:
        animate_episode(inst, res, animate, every=animate_every, kappa_star=cfg.kappa_star)
        wrote(animate, "animated floor")
    out = {**res.metrics, "stop_reason": res.stop_reason}  # why a failed episode stopped
    if json_out:
        emit_json({"instance": inst.name, **out})
    else:
        _print(inst, res.metrics)
    return out


def _backstop(time_limit: float | None) -> Backstop | None:
    """As the program with ``--time-limit``: the end at the cap that a step the episode cannot
    stop (checked between slots) would carry it past (bench/cli/watchdog.py)."""
    if time_limit is None or not is_program():
        return None
    at = backstop_at(time_limit, time.monotonic(), command_age())
    message = (
        f"error: --time-limit: the cap of {time_limit:g} s passed inside a step the episode "
        "cannot stop; no result (a checkout's first use compiles the SA kernels, about 20 s: "
        "run once without --time-limit)"
    )
    return Backstop(at, message).start()


def backstop_at(time_limit: float, now: float, age: float) -> float:
    """The monotonic instant the backstop acts: :data:`BACKSTOP_GRACE_S` past the cap, or past
    ``now`` when start-up (``age`` seconds) has spent it, so that the episode's own stop,
    after one slot, still comes first."""
    return max(now, now + time_limit - age) + BACKSTOP_GRACE_S


def _cap_start(time_limit: float) -> float:
    """The ``perf_counter`` instant ``--time-limit`` counts from: the command's start (the
    process's, as the program), moved earlier by the margin kept for printing and leaving."""
    return time.perf_counter() - command_age() - exit_margin(time_limit)


def _trace_as_channel(tree: dict[str, Any], trace: Path) -> dict[str, Any]:
    """``--trace FILE`` (old) is the channel model ``file`` reading FILE."""
    flat = flatten(tree)
    if "channel" in tree or any(k in flat for k in ("sigma", "uplink.sigma")):
        fail("--trace: replaces --channel/--sigma; give only one")
    return merge(tree, {"channel": {"model": "file", "params": {"path": str(trace)}}})


def _check(cfg: SimConfig, plan: Path | None) -> None:
    """What the episode's parts would reject or ignore, named before any work: an unknown
    scheme, assigner or channel model, channel settings for a scheme without a channel, and
    assigner parameters beside a replayed plan."""
    SCHEMES.get(cfg.scheme, "--scheme")  # an unknown name fails here, naming the flag
    if plan is None:
        online_method(cfg.mrta, "--mrta").online_params(cfg.assignment.params)
    elif cfg.assignment.params:
        fail("--param: --plan replaces the task assigner")
    if not uses_channel(cfg.scheme):
        said = ["--channel"] if cfg.channel is not None else []
        said += [f"--{k}" for k in sorted(cfg.uplink.model_fields_set)]
        if said:
            fail(f"{said[0]}: applies to --scheme comm, not {cfg.scheme}")
    if cfg.channel is not None:
        for key in sorted(set(SCHEME_READINGS) & cfg.channel.model_fields_set):
            deprecation(f"{key}= in the channel", f"give --{key.replace('_', '-')}")
        channel_model(cfg.channel)  # a bad model (or parameter) fails here, naming it


def _plan(inst: Instance, plan: Path | None) -> Any:
    """The ``--plan`` file, read against the instance (None when not given)."""
    if plan is None:
        return None

    return load_plan(plan, inst)


def _write_events(path: Path, events: list[dict[str, Any]], metrics: dict[str, Any]) -> None:
    with atomic_path(path) as tmp, tmp.open("w") as f:
        for ev in events:
            f.write(json.dumps(ev) + "\n")
        f.write(json.dumps({"event": "end", **metrics}) + "\n")


def _progress(run: Any) -> None:
    """A line on stderr every few seconds of a long episode (slot, deliveries, cap)."""
    done, n = run.prod.delivered_count, run.inst.n_tasks
    print(f"slot {run.t} of at most {run.cap}: {done}/{n} tasks delivered", file=sys.stderr)


def _print(inst: Instance, m: dict[str, Any]) -> None:
    table = Table(title=f"{inst.name}: scheme {m['scheme']}, seed {m['seed']}")
    table.add_column("metric")
    table.add_column("value", justify="right")
    for key, val in m.items():
        if key in ("scheme", "seed"):
            continue
        table.add_row(key, "-" if val is None else str(val))
    console.print(table)
