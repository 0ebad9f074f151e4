"""One form for what a run's config carries: the validated :class:`~sim.config.SimConfig` of
an episode and the :class:`~sim.channel.ChannelConfig` of a channel point.

A sweep or an experiment file may write an episode's settings in any spelling
:class:`SimConfig` accepts (its parts ``planner``, ``assignment``, ... or their fields flat;
the channel as a table with short keys C, S, D or long ones, or as a spec string). Planning
validates each run's settings and stores their compact dump (:func:`sim_dump`): the fields
given, by their flat names, and the channel as :meth:`ChannelConfig.flat`. Two spellings of
the same settings are one run (one key), a bad field fails before anything runs, and the
named sweeps plan the keys they planned before they became files. For that, the
assignment's ``params`` that were flat fields before issue 26 (``time_limit`` and
``iterations``) keep their old names in the dump (``mrta_time_limit``, ``mrta_iterations``):
the spelling of the stored runs' keys; :func:`sim_config` reads them back into ``params``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from pydantic import BaseModel, ValidationError

from bench.registry import method
from instances.errors import InputError
from sim.channel_config import ChannelConfig, channel_from_flat, parse_channel_spec
from sim.config import OLD_PARAMS, SimConfig
from sim.config import SCHEME_READINGS as READINGS

SCHEME_READINGS = frozenset(READINGS)
KEY_NAMES = {new: old for old, new in OLD_PARAMS.items()}  # params -> the stored keys' names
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
    data = _params_inside(flatten_sim(sim))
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


def _params_inside(sim: dict[str, Any]) -> dict[str, Any]:
    """The old flat names of the assignment's parameters (a dump's) back into ``params``."""
    old = {k: sim.pop(k) for k in OLD_PARAMS if k in sim}
    moved = {OLD_PARAMS[k]: v for k, v in old.items() if v is not None}
    if moved:
        sim["params"] = {**moved, **dict(sim.get("params") or {})}
    return sim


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
    params = _typed_params(cfg.assignment.mrta, out.pop("params", None) or {})
    for key, value in params.items():
        if key in KEY_NAMES:
            out[KEY_NAMES[key]] = value
        else:
            out.setdefault("params", {})[key] = value
    if cfg.channel is not None:
        out["channel"] = cfg.channel.flat()
        for name in SCHEME_READINGS & cfg.channel.model_fields_set:
            out.pop(name, None)  # the channel's reading, copied into the uplink part
    return out


def _typed_params(name: str, params: dict[str, Any]) -> dict[str, Any]:
    """The given parameters as the assigner method's model types them (60 and 60.0 are one
    run); a method without a model gets them as given."""
    if not params:
        return {}
    made = method(name, "sim.mrta").make_params(params)
    if not isinstance(made, BaseModel):
        return dict(params)
    return {k: getattr(made, k) for k in params}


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
