"""``agvbench channel analytic | montecarlo | trace | inspect``: the DESIGN s. 8 channel."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Annotated

import numpy as np
import typer
from rich.table import Table

from bench.cli.common import (
    PLOT_SUFFIXES,
    check_output,
    console,
    emit_json,
    one_line_errors,
    parse_int_list,
    wrote,
)
from bench.report.channel import (
    Row,
    analytic_rows,
    montecarlo_row,
    paper_fig4,
    plot_fig4,
    repro_markdown,
)
from instances.errors import InputError
from sim.channel import ChannelConfig, p_success
from sim.trace import ArrayTrace
from sim.trace_io import check_trace_size, load_trace_with_meta, save_trace

channel_app = typer.Typer(
    name="channel",
    help="Contention-based multi-link ALOHA uplink: closed form, Monte Carlo, traces.",
    no_args_is_help=True,
)

ChannelsOpt = Annotated[int, typer.Option("--channels", "-C", help="Orthogonal channels C >= 1.")]
SelectOpt = Annotated[
    str, typer.Option("--select", "-S", help="Copies per packet S (1 <= S <= C); list: 1,2,4.")
]
IntervalOpt = Annotated[
    str,
    typer.Option("--interval", "-D", help="Transmit interval D >= 1 (P_t = 1/D); list: 1,2,10."),
]
AgentsOpt = Annotated[
    str, typer.Option("--agents", "-K", help="Fleet sizes: K, A:B (inclusive), A:B:STEP or K1,K2.")
]
SigmaOpt = Annotated[float, typer.Option("--sigma", help="Per-copy error probability in [0, 1].")]
AccessOpt = Annotated[
    str,
    typer.Option(
        "--access", help="random/bernoulli (w.p. 1/D per slot) or fixed/periodic (every D slots)."
    ),
]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print the rows as one JSON list.")]


MAX_GRID_POINTS = 100_000  # K x S x D points of one command: a table of more is not read


def check_grid(*sizes: int) -> None:
    if math.prod(sizes) > MAX_GRID_POINTS:
        raise InputError(
            f"{' x '.join(map(str, sizes))} points exceed the limit of {MAX_GRID_POINTS:,}",
            field="--agents/--select/--interval",
        )


def _configs(
    channels: int, select: str, interval: str, sigma: float, access: str
) -> list[ChannelConfig]:
    selects = parse_int_list(select, "--select")
    intervals = parse_int_list(interval, "--interval")
    check_grid(len(selects), len(intervals))
    cfgs: list[ChannelConfig] = []
    for d in intervals:
        for s in selects:
            try:
                cfgs.append(ChannelConfig(channels, s, d, sigma, access))
            except InputError as e:
                flag = {"select": "--select", "channels": "--channels", "interval": "--interval"}
                flag["schedule"] = "--access"
                raise InputError(str(e), field=flag.get(e.field or "", f"--{e.field}")) from None
    return cfgs


def _table(rows: list[Row], title: str, stderr: bool = False) -> None:
    t = Table(title=title)
    cols = ["agents", "channels", "select", "interval", "sigma", "p_success", "throughput"]
    if stderr:
        cols += ["stderr", "p_closed"]
    for c in cols:
        t.add_column(c, justify="right")
    for r in rows:
        t.add_row(*(f"{r[c]:.6g}" if isinstance(r[c], float) else str(r[c]) for c in cols))
    console.print(t)


def _write_csv(rows: list[Row], path: Path) -> None:
    from instances.writers import atomic_path

    with atomic_path(path) as tmp, tmp.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    wrote(path, f"{len(rows)} rows")


@channel_app.command()
@one_line_errors
def analytic(
    channels: ChannelsOpt = 60,
    select: SelectOpt = "1",
    interval: IntervalOpt = "2",
    agents: AgentsOpt = "1:100",
    sigma: SigmaOpt = 0.0,
    json_out: JsonOpt = False,
    csv_path: Annotated[
        Path | None, typer.Option("--csv", help="Also write the rows to this CSV.")
    ] = None,
    plot: Annotated[
        Path | None,
        typer.Option(
            "--plot",
            help="Draw Fig. 4 panels to this PNG: (a) throughput vs K per D (first S), "
            "(b) P_success vs K per S and (c) throughput vs K per S (first D).",
        ),
    ] = None,
) -> None:
    """Closed-form P_success and throughput eta = K P_success over a grid of K, S, D."""
    check_output(csv_path, "--csv", (".csv",))
    check_output(plot, "--plot", PLOT_SUFFIXES)
    cfgs = _configs(channels, select, interval, sigma, "bernoulli")
    ks = parse_int_list(agents, "--agents")
    check_grid(len(cfgs), len(ks))
    rows = analytic_rows(cfgs, ks)
    if csv_path is not None:
        _write_csv(rows, csv_path)
    if plot is not None:
        s0, d0 = cfgs[0].select, cfgs[0].interval
        plot_fig4(
            [r for r in rows if r["select"] == s0],
            [r for r in rows if r["interval"] == d0],
            plot,
        )
        wrote(plot, "figure")
    if json_out:
        emit_json(rows)
    else:
        _table(rows, f"closed form, C={channels}, sigma={sigma:g}")


@channel_app.command()
@one_line_errors
def montecarlo(
    channels: ChannelsOpt = 60,
    select: SelectOpt = "1",
    interval: IntervalOpt = "2",
    agents: AgentsOpt = "10",
    sigma: SigmaOpt = 0.0,
    access: AccessOpt = "bernoulli",
    slots: Annotated[
        int, typer.Option("--slots", help="Simulated slots per point (>= 2).")
    ] = 100_000,
    seed: Annotated[
        int, typer.Option("--seed", help="Seed; each point uses (seed, C, S, D, K).")
    ] = 0,
    json_out: JsonOpt = False,
) -> None:
    """Monte Carlo estimate of P_success with its standard error, next to the closed form."""
    if slots < 2:
        raise InputError(f"must be >= 2, got {slots}", field="--slots")
    cfgs = _configs(channels, select, interval, sigma, access)
    ks = parse_int_list(agents, "--agents")
    check_grid(len(cfgs), len(ks))
    check_trace_size(slots, max(ks), field="--slots")  # each point simulates slots x K
    rows = [montecarlo_row(c, k, slots, seed) for c in cfgs for k in ks]
    if json_out:
        emit_json(rows)
    else:
        _table(rows, f"Monte Carlo, {slots} slots, seed {seed}, access={access}", stderr=True)


@channel_app.command()
@one_line_errors
def trace(
    output: Annotated[
        Path, typer.Option("--output", "-o", help="Trace file to write: .npz or .csv.")
    ],
    channels: ChannelsOpt = 60,
    select: Annotated[int, typer.Option("--select", "-S", help="Copies per packet S.")] = 1,
    interval: Annotated[int, typer.Option("--interval", "-D", help="Transmit interval D.")] = 2,
    agents: Annotated[int, typer.Option("--agents", "-K", help="Fleet size K.")] = 10,
    sigma: SigmaOpt = 0.0,
    access: AccessOpt = "bernoulli",
    slots: Annotated[int, typer.Option("--slots", help="Slots in the trace (>= 1).")] = 10_000,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the trace.")] = 0,
    channel: Annotated[
        str | None,
        typer.Option(
            "--channel",
            help="Any channel model as a spec (simulate's --channel, e.g. "
            "model=mymod:MyChannel,key=value), instead of -C/-S/-D/--sigma/--access.",
        ),
    ] = None,
    json_out: JsonOpt = False,
) -> None:
    """Generate a seeded reception trace (slots x AGVs) and save it for --trace replay."""
    check_output(output, "--output", (".npz", ".csv"))
    if channel is not None and (channels, select, interval, sigma, access) != (
        60,
        1,
        2,
        0.0,
        "bernoulli",
    ):
        raise InputError("give --channel or -C/-S/-D/--sigma/--access, not both", field="--channel")
    if channel is not None:
        from bench.experiments.channel_sweep import channel_config

        cfg = channel_config(channel)
    else:
        cfg = _configs(channels, str(select), str(interval), sigma, access)[0]
    for flag, v in (("--agents", agents), ("--slots", slots)):
        if v < 1:
            raise InputError(f"must be >= 1, got {v}", field=flag)
    check_trace_size(slots, agents, field="--slots")
    tr = _draw(cfg, agents, slots, seed)
    try:
        save_trace(tr, output, channel=cfg, seed=seed)
    except OSError as e:
        raise InputError(f"cannot write {output}: {e.strerror}", field="--output") from None
    closed = p_success(cfg, agents) if cfg.is_aloha else None
    summary = {
        "path": str(output),
        "agents": agents,
        "slots": slots,
        "seed": seed,
        "channel": cfg.spec(),
        "uplink_rate": float(tr.ok.mean()),
        "p_success": closed,
    }
    if json_out:
        emit_json(summary)
    else:
        versus = f" (closed form {closed:.4f})" if closed is not None else ""
        console.print(
            f"wrote {output}: {slots} slots x {agents} AGVs, {cfg.spec()}, seed {seed}; "
            f"uplink rate {summary['uplink_rate']:.4f}{versus}"
        )


def _draw(cfg: ChannelConfig, agents: int, slots: int, seed: int) -> ArrayTrace:
    """The model's trace, every slot materialised (a model may return any reception trace)."""
    from bench.registry import channel_model

    tr = channel_model(cfg).trace(agents, slots, np.random.default_rng(seed))
    if isinstance(tr, ArrayTrace) and tr.n_slots == slots:
        return tr
    return ArrayTrace(np.array([np.asarray(tr.uplink(t), dtype=bool) for t in range(slots)]))


@channel_app.command()
@one_line_errors
def inspect(
    path: Annotated[Path, typer.Argument(help="Trace file (.npz or .csv slot,agv,uplink_ok).")],
    agents: Annotated[
        int | None, typer.Option("--agents", "-K", help="Check it has this many AGVs.")
    ] = None,
    json_out: JsonOpt = False,
) -> None:
    """Check a trace file (e.g. from a network simulator or testbed) and summarise it."""
    if agents is not None and agents < 1:
        raise InputError(f"must be >= 1, got {agents}", field="--agents")
    tr, meta = load_trace_with_meta(path, n_agents=agents)
    rates = tr.ok.mean(axis=0)
    summary = {
        "path": str(path),
        "agents": tr.n_agents,
        "slots": tr.n_slots,
        "seed": meta.seed,
        "channel": meta.channel,
        "uplink_rate": float(tr.ok.mean()),
        "uplink_rate_min_agv": float(rates.min()),
        "uplink_rate_max_agv": float(rates.max()),
    }
    made_by = ChannelConfig(**meta.channel) if meta.channel is not None else None
    if made_by is not None and made_by.is_aloha:
        summary["p_success"] = p_success(made_by, tr.n_agents)
    if json_out:
        emit_json(summary)
        return
    t = Table(title=str(path), show_header=False)
    for k, v in summary.items():
        t.add_row(k, f"{v:.6g}" if isinstance(v, float) else str(v))
    console.print(t)


@channel_app.command()
@one_line_errors
def repro(
    plot: Annotated[
        Path | None, typer.Option("--plot", help="Also draw the paper's Fig. 4 to this PNG.")
    ] = None,
    mc_slots: Annotated[
        int, typer.Option("--mc-slots", help="Monte Carlo slots per point (>= 2).")
    ] = 200_000,
) -> None:
    """The closed-form reproduction of the paper's channel claims (docs/results/channel.md)."""
    if mc_slots < 2:
        raise InputError(f"must be >= 2, got {mc_slots}", field="--mc-slots")
    check_output(plot, "--plot", PLOT_SUFFIXES)
    print(repro_markdown(mc_slots), end="")
    if plot is not None:
        paper_fig4(plot)
        wrote(plot, "the paper's Fig. 4")


def register(app: typer.Typer) -> None:
    """Add ``agvbench channel ...`` to the main app."""
    app.add_typer(channel_app, name="channel")
