"""One form for what a run's config carries: the validated :class:`~sim.config.SimConfig` of
an episode and the :class:`~sim.channel.ChannelConfig` of a channel point.

A sweep or an experiment file may write an episode's settings in any spelling
:class:`SimConfig` accepts (its parts ``planner``, ``assignment``, ... or their fields flat;
the channel as a table with short keys C, S, D or long ones, or as a spec string). Planning
validates each run's settings and stores their compact dump (:func:`sim_dump`): the fields
given, by their flat names, and the channel as :meth:`ChannelConfig.flat`. Two spellings of
the same settings are one run (one key), a bad field fails before anything runs, and the
named sweeps plan the keys they planned before they became files.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from pydantic import BaseModel, ValidationError

from bench.registry import method
from instances.errors import InputError
from sim.channel_config import ChannelConfig, channel_from_flat, parse_channel_spec
from sim.config import SCHEME_READINGS as READINGS
from sim.config import SimConfig

SCHEME_READINGS = frozenset(READINGS)
_PARTS = tuple(n for n in SimConfig.model_fields if n != "channel")  # floor, planner, ...


def flatten_sim(sim: Mapping[str, Any]) -> dict[str, Any]:
    """The part tables of ``sim`` lifted to flat field names (no validation: a block's base
    may be completed by its axes)."""
    out: dict[str, Any] = {}
    for key, value in sim.items():
        if key in _PARTS and isinstance(value, Mapping):
            out.update(value)
        else:
            out[key] = value
    return out


def sim_config(sim: Mapping[str, Any], field: str = "sim") -> SimConfig:
    """The validated settings of a run's ``sim`` table; a bad one is an :class:`InputError`
    naming ``field.<name>``."""
    data = dict(sim)
    chan = data.get("channel")
    try:
        if isinstance(chan, Mapping):
            data["channel"] = channel_from_flat(dict(chan))
        return SimConfig.model_validate(data)
    except ValidationError as e:
        err = e.errors()[0]
        where = ".".join(str(p) for p in err["loc"])
        raise InputError(
            f"{err['msg'].removeprefix('Value error, ')}", field=f"{field}.{where}".rstrip(".")
        ) from None
    except InputError as e:
        raise within(e, field) from None


def within(e: InputError, field: str) -> InputError:
    """``e`` with its field named inside ``field`` (``sim`` + ``C`` -> ``sim.C``)."""
    return InputError(str(e), field=f"{field}.{e.field}" if e.field else field)


def sim_dump(cfg: SimConfig) -> dict[str, Any]:
    """The compact form a run's config carries: each part's fields that were given, flat; the
    channel as :meth:`ChannelConfig.flat` (a reading the channel gives, such as its downlink,
    only there)."""
    out: dict[str, Any] = {}
    for part in _PARTS:
        model: BaseModel = getattr(cfg, part)
        out.update(model.model_dump(include=set(model.model_fields_set)))
    if cfg.channel is not None:
        out["channel"] = cfg.channel.flat()
        for name in SCHEME_READINGS & cfg.channel.model_fields_set:
            out.pop(name, None)  # the channel's reading, copied into the uplink part
    return out


def channel_dump(channel: Mapping[str, Any] | str | ChannelConfig) -> dict[str, Any]:
    """A channel point's compact form (a channel run's ``channel``)."""
    if isinstance(channel, str):
        return parse_channel_spec(channel).flat()
    if isinstance(channel, ChannelConfig):
        return channel.flat()
    return channel_from_flat(dict(channel)).flat()


def check_method(config: dict[str, Any]) -> None:
    """A solve run's method exists and takes its ``params`` (before anything runs)."""
    if not isinstance(config.get("method"), str):
        raise InputError("a solve run names its method", field="method")
    params = config.get("params", {})
    if not isinstance(params, dict):
        raise InputError(f"expected a table of parameters, got {params!r}", field="params")
    m = method(config["method"], "method")
    try:
        m.make_params(params)
    except ValidationError as e:
        err = e.errors()[0]
        where = ".".join(str(p) for p in err["loc"])
        raise InputError(f"{m.name}: {err['msg']}", field=f"params.{where}") from None


def canonical_config(kind: str, config: dict[str, Any]) -> dict[str, Any]:
    """``config`` with its episode settings (``sim``) and, for a channel run, its channel in
    the compact form; everything else as given."""
    out = dict(config)
    if isinstance(out.get("sim"), Mapping):
        out["sim"] = sim_dump(sim_config(out["sim"]))
    if kind == "solve":
        check_method(out)
    if kind == "channel" and "channel" in out:
        try:
            out["channel"] = channel_dump(out["channel"])
        except InputError as e:
            raise within(e, "channel") from None
    return out
