"""``agvbench simulate``: one episode of the floor simulator under a navigation scheme.

INSTANCE is an instance file, or ``gen:PRESET[,key=value...]`` to generate one in memory
(e.g. ``gen:paper,agents=40,seed=1``). Every physics flag defaults to the value of the same
field of :class:`sim.config.SimConfig`.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated, Any

import typer
from pydantic import ValidationError
from rich.table import Table

from bench import compose  # compose.simulate: a test replaces it to see it is not reached
from bench.cli.common import (
    check_output,
    console,
    emit_json,
    fail,
    pydantic_one_line,
    wrote,
)
from bench.cli.instances import build_config
from bench.experiments.channel_sweep import channel_config
from bench.registry import SCHEMES, online_method
from instances.errors import InputError
from instances.generate import generate
from instances.io import load_instance, load_plan
from instances.limits import is_ascii_int
from instances.model import Instance
from instances.spec import parse_pairs
from instances.writers import atomic_path
from sim.animate import animate_episode
from sim.config import SimConfig, uses_channel


def _h(name: str) -> str:
    """Help text of a SimConfig field with its default."""
    f = SimConfig.field(name)
    return f"{f.description} [default: {f.default}]"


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
    app.command(name="simulate")(simulate_cmd)


def simulate_cmd(
    instance: Annotated[str, typer.Argument(help="Instance file, or gen:PRESET[,key=value...].")],
    scheme: Annotated[str, typer.Option(help=_h("scheme"))] = "comm",
    sigma: Annotated[float | None, typer.Option(help=_h("sigma"))] = None,
    select: Annotated[int | None, typer.Option(help=_h("select"))] = None,
    channel: Annotated[
        str | None,
        typer.Option(
            help="Channel spec, e.g. C=60,S=2,D=2,sigma=0.1 (the contention model), "
            "model=independent,sigma=0.1,S=2, model=file,path=t.npz or "
            "model=package.module:attr,key=value (a plugin; agvbench methods lists models)."
        ),
    ] = None,
    trace: Annotated[
        Path | None, typer.Option(help="Reception trace file (.npz or .csv slot,agv,uplink_ok).")
    ] = None,
    plan: Annotated[
        Path | None, typer.Option(help="Plan file (agvbench solve) replayed instead of MRTA.")
    ] = None,
    mrta: Annotated[str, typer.Option(help=_h("mrta"))] = "sa",
    mrta_time_limit: Annotated[float | None, typer.Option(help=_h("mrta_time_limit"))] = None,
    mrta_iterations: Annotated[int | None, typer.Option(help=_h("mrta_iterations"))] = None,
    seed: Annotated[
        int, typer.Option(help="Episode seed (assigner, channel, recovery jitter).")
    ] = 0,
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
            help="Wall-clock safety cap of the episode (s): a cut episode is failed and says so."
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
    physics: Annotated[str | None, typer.Option(help=_h("physics"))] = None,
    collision_delay: Annotated[int | None, typer.Option(help=_h("collision_delay"))] = None,
    collision_jitter: Annotated[int | None, typer.Option(help=_h("collision_jitter"))] = None,
    congestion_delay: Annotated[int | None, typer.Option(help=_h("congestion_delay"))] = None,
    radius: Annotated[int | None, typer.Option(help=_h("radius"))] = None,
    kappa_star: Annotated[int | None, typer.Option(help=_h("kappa_star"))] = None,
    p_congestion: Annotated[int | None, typer.Option(help=_h("p_congestion"))] = None,
    safety_stay: Annotated[int | None, typer.Option(help=_h("safety_stay"))] = None,
    local_memory: Annotated[int | None, typer.Option(help=_h("local_memory"))] = None,
    slot_cap: Annotated[int | None, typer.Option(help=_h("slot_cap"))] = None,
    downlink: Annotated[str | None, typer.Option(help=_h("downlink"))] = None,
    fallback: Annotated[str | None, typer.Option(help=_h("fallback"))] = None,
    stale_after: Annotated[int | None, typer.Option(help=_h("stale_after"))] = None,
    map_horizon: Annotated[int | None, typer.Option(help=_h("map_horizon"))] = None,
    hold_slots: Annotated[int | None, typer.Option(help=_h("hold_slots"))] = None,
    astar_slack: Annotated[int | None, typer.Option(help=_h("astar_slack"))] = None,
    astar_heuristic: Annotated[str | None, typer.Option(help=_h("astar_heuristic"))] = None,
) -> None:
    """Run one episode and print its metrics (makespan, collisions, congestion, ...).

    Exits 1 when the episode fails (the slot cap is reached before every task is delivered),
    with one line on stderr saying so; ``--allow-failed`` keeps exit 0 (``"failed"`` is in
    the metrics either way).
    """
    given = {k: v for k, v in locals().items() if k != "allow_failed"}
    try:
        metrics = _run(**given)
    except InputError as e:  # reported here: one line, exit 2 (never a traceback)
        fail(e.one_line())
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
    scheme: str,
    sigma: float | None,
    select: int | None,
    channel: str | None,
    trace: Path | None,
    plan: Path | None,
    mrta: str,
    mrta_time_limit: float | None,
    mrta_iterations: int | None,
    seed: int,
    json_out: bool,
    events: Path | None,
    animate: Path | None,
    animate_every: int,
    time_limit: float | None,
    **physics: Any,
) -> dict[str, Any]:
    collision_delay = physics.pop("collision_delay")
    downlink = physics.pop("downlink")
    if seed < 0:
        fail(f"--seed: must be >= 0, got {seed}")
    if animate_every < 1:
        fail(f"--animate-every: must be >= 1, got {animate_every}")
    inputs = tuple(p for p in (instance, plan, trace) if p is not None)
    check_output(events, "--events", inputs=inputs)
    check_output(animate, "--animate", (".gif",), inputs=inputs)

    SCHEMES.get(scheme, "--scheme")  # an unknown name fails here, naming the flag
    if plan is None:
        online_method(mrta, "--mrta")
    channel_flags = {"--sigma": sigma, "--select": select, "--channel": channel}
    readings = {"--downlink": downlink, "--fallback": physics.get("fallback")}
    readings["--stale-after"] = physics.get("stale_after")
    _check_channel_flags(scheme, {**channel_flags, "--trace": trace, **readings})
    if plan is not None and (mrta_time_limit is not None or mrta_iterations is not None):
        fail("--mrta-time-limit/--mrta-iterations: --plan replaces the task assigner")
    fields: dict[str, Any] = dict(
        scheme=scheme,
        mrta=mrta,
        sigma=sigma,
        select=select,
        channel=_parse_channel(channel),
        mrta_time_limit=mrta_time_limit,
        mrta_iterations=mrta_iterations,
        collision_delay=collision_delay,
        downlink=downlink,
        record_events=events is not None or animate is not None,
        **physics,
    )
    cfg = _sim_config(fields)
    inst = load_instance_arg(instance)
    the_plan, the_trace = _plan_and_trace(inst, cfg, plan, trace)

    res = compose.simulate(
        inst, cfg, seed, plan=the_plan, trace=the_trace, time_limit=time_limit, progress=_progress
    )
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


def _check_channel_flags(scheme: str, given: dict[str, Any]) -> None:
    """The channel flags apply to a scheme that uses the channel; a trace replaces the
    channel and sigma."""
    if not uses_channel(scheme):
        for flag, val in given.items():
            if val is not None:
                fail(f"{flag}: applies to --scheme comm, not {scheme}")
    if given["--trace"] is not None and (
        given["--channel"] is not None or given["--sigma"] is not None
    ):
        fail("--trace: replaces --channel/--sigma; give only one")


def _parse_channel(channel: str | None) -> Any:
    """``--channel C=..,S=..`` parsed once, here at the edge; a bad key or a model (or a
    parameter) the registry rejects fails naming it."""
    return None if channel is None else channel_config(channel)


def _sim_config(fields: dict[str, Any]) -> SimConfig:
    """The episode's config from the given flags; a rejected value names its flag, not the
    config part (planner.radius -> --radius)."""
    try:
        return SimConfig(**{k: v for k, v in fields.items() if v is not None})
    except ValidationError as e:
        err = e.errors()[0]
        msg = err["msg"].replace("\n", " ").removeprefix("Value error, ")
        name = str(err["loc"][-1]) if err["loc"] else ""
        fail(f"--{name.replace('_', '-')}: {msg}" if name else f"--{msg}")


def _plan_and_trace(
    inst: Instance, cfg: SimConfig, plan: Path | None, trace: Path | None
) -> tuple[Any, Any]:
    """The ``--plan`` and ``--trace`` files, read against the instance (None when not given)."""
    the_plan = the_trace = None
    if plan is not None:
        the_plan = load_plan(plan, inst)
    if trace is not None:
        from sim.trace_io import load_trace  # pandas, 0.3 s CPU: only --trace needs it

        the_trace = load_trace(trace, n_agents=inst.n_agents, min_slots=cfg.cap_for(inst) + 1)
    return the_plan, the_trace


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
