"""The channel sweep's model (``named/channel.toml``, parameter ``channel``): the comm scheme
over one channel model (``--channel``, a built-in or a plugin) against K, beside the local and
ideal-comm references -- how a user's channel model is compared with the paper's.

The model's spec enters the runs' ``sim.channel`` as :meth:`ChannelConfig.flat` (the keys
given, the default model left out), so the default ``C=60,S=1,D=2`` plans exactly the runs
of Fig. 7's S = 1 row at the same K and the store computes them once.
"""

from __future__ import annotations

from typing import Any

from bench.registry import channel_model
from sim.channel import ChannelConfig, parse_channel_spec

DEFAULT_CHANNEL = "C=60,S=1,D=2"  # the paper's Fig. 7 setting with one copy


def channel_spec(channel: dict[str, Any]) -> str:
    """``{"C": 60, "S": 2, "D": 2, "sigma": 0.1}`` -> ``"C=60,S=2,D=2,sigma=0.1"``."""
    return ",".join(f"{k}={v}" for k, v in channel.items())


def channel_config(spec: str) -> ChannelConfig:
    """``spec`` parsed, its model resolved and built (a bad one fails here, naming the flag's
    field, before anything is planned)."""
    cfg = parse_channel_spec(spec)
    channel_model(cfg)
    return cfg


def canonical_spec(spec: str) -> str:
    """The compact canonical form of ``spec`` (what a sweep variant records)."""
    return channel_spec(channel_config(spec).flat())
