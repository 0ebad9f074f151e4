"""The channel sweep: the comm scheme over one channel model (``--channel``, a built-in or a
plugin) against K, beside the local and ideal-comm references -- how a user's channel model
is compared with the paper's.

The model's spec enters the runs' ``sim.channel`` dict as :meth:`ChannelConfig.flat` (the
keys given, the default model left out), so the default ``C=60,S=1,D=2`` plans exactly the
runs of Fig. 7's S = 1 row at the same K and the store computes them once.
"""

from __future__ import annotations

from bench.experiments.paper_sweeps import DEFAULT_MRTA, PAPER_K, SCHEMES, _paper, _sim
from bench.experiments.plan import QUICK_SEEDS, SEEDS, Axis, Block, Sweep
from bench.experiments.runs import channel_spec
from bench.registry import channel_model
from sim.channel import ChannelConfig, parse_channel_spec

DEFAULT_CHANNEL = "C=60,S=1,D=2"  # the paper's Fig. 7 setting with one copy


def channel_config(spec: str) -> ChannelConfig:
    """``spec`` parsed, its model resolved and built (a bad one fails here, naming the flag's
    field, before anything is planned)."""
    cfg = parse_channel_spec(spec)
    channel_model(cfg)
    return cfg


def canonical_spec(spec: str) -> str:
    """The compact canonical form of ``spec`` (what a sweep variant records)."""
    return channel_spec(channel_config(spec).flat())


def channel(quick: bool, mrta: str = DEFAULT_MRTA, spec: str = DEFAULT_CHANNEL) -> Sweep:
    """comm over the channel ``spec`` vs K, with the local and comm-ideal references."""
    flat = channel_config(spec).flat()
    label = f"comm {channel_spec(flat)}"
    k_axis = Axis("K", (10, 30, 60) if quick else PAPER_K, paths=("instance.agents",))
    seeds = QUICK_SEEDS if quick else SEEDS
    over = {"instance": _paper(quick), "sim": _sim(quick, mrta, scheme="comm", channel=flat)}
    plain = {"instance": _paper(quick), "sim": _sim(quick, mrta)}
    refs = {k: SCHEMES[k] for k in ("local", "comm ideal")}
    return Sweep(
        name="channel",
        title=f"makespan vs K over the channel {channel_spec(flat)}",
        figure="fig5",  # one line per scheme against K
        blocks=(
            Block("episode", over, (k_axis,), seeds, point={"scheme": label}),
            Block("episode", plain, (Axis("scheme", tuple(refs), variants=refs), k_axis), seeds),
        ),
        metrics=("makespan", "failed", "collisions", "uplink_success_rate", "mean_info_age"),
    )
