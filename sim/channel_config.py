"""The typed channel of an episode, :class:`ChannelConfig`, and its ``--channel`` spec.

``model`` names the channel model that makes the episode's reception trace
(:mod:`sim.channel_models`): the multi-link ALOHA family (``contention``, its
contention-free ``tdma`` band and ``silent``) with C, S, D, sigma and schedule;
``independent`` (each of S copies lost w.p. sigma, no contention); ``ideal``; ``file`` (a
recorded trace, ``path=`` and ``past_end=``); or a plugin's ``package.module:attr`` /
installed entry-point name (checked by ``bench.registry`` where an episode is composed),
whose own parameters travel in ``params``. ``downlink`` and ``senders`` apply to every model.
"""

from __future__ import annotations

import re
from typing import Any, Literal, get_args

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from instances.errors import InputError
from instances.spec import parse_pairs

Schedule = Literal["random", "fixed"]
Downlink = Literal["uplink_ok", "all"]
Senders = Literal["all", "busy"]
Mode = Literal["contention", "tdma", "silent"]
#: the comm scheme with a stale map (docs/simulator.md "The paper's fallback")
Fallback = Literal["none", "local"]
#: built-in channel models (bench.registry registers each; anything else is a plugin)
BuiltinModel = Literal["contention", "tdma", "silent", "independent", "ideal", "file"]
ParamValue = str | int | float | bool

SCHEDULES: tuple[str, ...] = get_args(Schedule)
DOWNLINK_MODES: tuple[str, ...] = get_args(Downlink)
ALOHA: tuple[str, ...] = get_args(Mode)
BUILTIN_MODELS: tuple[str, ...] = get_args(BuiltinModel)
DEFAULT_MODEL = "contention"
# Older spellings, accepted on input: DESIGN's access=bernoulli|periodic, mode=, the hyphen.
_LEGACY_SCHEDULE = {"bernoulli": "random", "periodic": "fixed"}
_SPELLINGS = {"uplink-ok": "uplink_ok"}
# A plugin: package.module:attr, or the name of an installed entry point.
_PLUGIN_NAME = re.compile(r"[A-Za-z_][\w.\-]*(:[A-Za-z_][\w.]*)?")

# Documented limits (docs/channel.md). Generation costs O(copies) whatever C is, but the
# closed form's exact path is O(S) big rationals of size ~S log C per factor, and a phase or
# a channel index must fit numpy's int64; these bounds are far above any setting of the
# paper (C <= 60, S <= 30, D <= 50) and keep every call cheap.
MAX_CHANNELS = 10_000
MAX_SELECT = 64
MAX_INTERVAL = 1_000_000
MAX_STALE = 10_000  # slots; a map horizon's order (sim.config.MAX_LOOKAHEAD)

# Positional order of the constructor (kept from the dataclass this model replaced).
_POSITIONAL = ("channels", "select", "interval", "sigma", "schedule", "downlink")
# The fields each built-in model reads (besides downlink and senders, read by every model);
# setting another one is an error rather than silently ignored.
_ALOHA_FIELDS = ("channels", "select", "interval", "sigma", "schedule")
_READS: dict[str, tuple[str, ...]] = {
    **dict.fromkeys(ALOHA, _ALOHA_FIELDS),
    "independent": ("select", "sigma"),
    "ideal": (),
    "file": ("params",),
}
_FILE_PARAMS = ("path", "past_end")
PAST_END_RULES = ("wrap", "lost", "error")  # model=file past_end: sim.trace PastEnd
#: fields every model reads: the downlink, the senders and the comm scheme's fallback
EVERY_MODEL = ("model", "downlink", "senders", "fallback", "stale_after")


class ChannelConfig(BaseModel):
    """One uplink channel and the reading of each point the paper leaves open. Validated on
    construction; any bad value raises :class:`InputError` naming the field."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    model: BuiltinModel | str = Field(
        default=DEFAULT_MODEL,
        description="Channel model: contention (multi-link ALOHA), tdma, silent, independent "
        "(no contention, each copy lost w.p. sigma), ideal, file (path=, past_end=), or a "
        "plugin's package.module:attr (agvbench methods lists them).",
    )
    channels: int = Field(
        default=1, ge=1, le=MAX_CHANNELS, description="C: orthogonal channels (RRUs) shared."
    )
    select: int = Field(
        default=1, ge=1, description="S: distinct channels a packet is copied on (ALOHA: <= 64)."
    )
    interval: int = Field(
        default=1, ge=1, le=MAX_INTERVAL, description="D: mean slots between transmissions."
    )
    sigma: float = Field(default=0.0, ge=0.0, le=1.0, description="Per-copy error probability.")
    schedule: Schedule = Field(
        default="random",
        description="random: transmit w.p. 1/D each slot (the paper's analysis); fixed: once "
        "every D slots at a random offset per AGV (the paper's 'every D time slots').",
    )
    downlink: Downlink = Field(
        default="uplink_ok",
        description="Who hears the map broadcast in a slot: uplink_ok (the AGVs that "
        "successfully reported, the paper's Section 4.4) or all (the AP broadcasts).",
    )
    senders: Senders = Field(
        default="all",
        description="all: every AGV transmits on its schedule; busy: only AGVs holding a task "
        "(an idle AGV stays silent and takes no channel).",
    )
    fallback: Fallback = Field(
        default="none",
        description="The comm scheme with a stale map: none (plans and checks on it as on a "
        "fresh one) or local (the paper's 'reverts to a local reasoning mode': the local "
        "scheme's safety stay, stale routes uncertain in the conflict check).",
    )
    stale_after: int = Field(
        default=0,
        ge=0,
        le=MAX_STALE,
        description="With fallback=local: a map or a route older than this many slots is "
        "stale (0: any but this slot's broadcast, the paper's 'no new map').",
    )
    params: dict[str, ParamValue] = Field(
        default_factory=dict,
        description="Parameters of the file model (path, past_end) or of a plugin model, "
        "passed to it by name.",
    )

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        if len(args) > len(_POSITIONAL):
            raise InputError(f"at most {len(_POSITIONAL)} positional fields", field="channels")
        for name, value in zip(_POSITIONAL, args, strict=False):
            if name in kwargs:
                raise InputError(f"{name} given twice", field=name)
            kwargs[name] = value
        try:
            super().__init__(**kwargs)
        except ValidationError as e:
            raise _input_error(e) from None

    @model_validator(mode="before")
    @classmethod
    def _spellings(cls, data: Any) -> Any:
        """Old names ``access`` (bernoulli|periodic) and ``mode`` (contention|tdma|silent),
        and ``uplink-ok``, are accepted."""
        if not isinstance(data, dict):
            return data
        data = dict(data)
        _rename(data, "access", "schedule", _LEGACY_SCHEDULE)
        _rename(data, "mode", "model", {m: m for m in ALOHA})
        for key in ("schedule", "downlink"):
            value = data.get(key)
            if isinstance(value, str):
                data[key] = _LEGACY_SCHEDULE.get(value, _SPELLINGS.get(value, value))
        return data

    @field_validator("model")
    @classmethod
    def _model_name(cls, value: str) -> str:
        if value not in BUILTIN_MODELS and not _PLUGIN_NAME.fullmatch(value):
            raise ValueError(f"must be one of {', '.join(BUILTIN_MODELS)} or package.module:attr")
        return value

    @field_validator("channels", "select", "interval", "stale_after", mode="before")
    @classmethod
    def _integer(cls, value: Any) -> Any:
        if isinstance(value, bool) or not isinstance(value, int | np.integer):
            raise ValueError(f"must be an integer, got {value!r}")
        return int(value)

    @field_validator("sigma", mode="before")
    @classmethod
    def _number(cls, value: Any) -> Any:
        if isinstance(value, bool) or not isinstance(value, int | float | np.floating):
            raise ValueError(f"must be a number, got {value!r}")
        return float(value)

    @model_validator(mode="after")
    def _fits_the_model(self) -> ChannelConfig:
        reads = self.reads()
        for name, info in type(self).model_fields.items():
            unused = name not in (*reads, *EVERY_MODEL)
            if unused and getattr(self, name) != info.get_default(call_default_factory=True):
                raise InputError(f"model {self.model} does not use {name}", field=name)
        if self.is_aloha and self.select > MAX_SELECT:  # the closed form's cost; not independent
            raise InputError(
                f"select must be <= {MAX_SELECT} (a documented limit, docs/channel.md), got "
                f"{self.select}",
                field="select",
            )
        if self.is_aloha and self.select > self.channels:
            raise InputError(
                f"select S={self.select} exceeds channels C={self.channels}", field="select"
            )
        if self.model == "file":
            _check_file_params(self.params)
        return self

    @property
    def is_aloha(self) -> bool:
        """The multi-link ALOHA family (contention, tdma, silent): C, S, D, closed form."""
        return self.model in ALOHA

    @property
    def mode(self) -> str:
        """The old name of the ALOHA family's model (contention, tdma or silent)."""
        return self.model

    @property
    def p_transmit(self) -> float:
        """P_t = 1/D: per-slot transmit probability (``fixed``: long-run fraction)."""
        return 1.0 / self.interval

    def reads(self) -> tuple[str, ...]:
        """The fields this config's model reads besides downlink and senders (a plugin: its
        ``params``)."""
        return _READS.get(self.model, ("params",))

    def to_dict(self) -> dict[str, Any]:
        return self.model_dump()

    def spec(self) -> str:
        """The canonical spec string, parseable by :func:`parse_channel_spec`."""
        parts = [f"model={self.model}"]
        for name in self.reads():
            if name != "params":
                value = getattr(self, name)
                text = f"{value:g}" if name == "sigma" else str(value)
                parts.append(f"{_SHORT.get(name, name)}={text}")
        parts += [f"downlink={self.downlink}", f"senders={self.senders}"]
        if self.fallback != "none" or self.stale_after:  # spec strings stay as before
            parts += [f"fallback={self.fallback}", f"stale_after={self.stale_after}"]
        parts += [f"{k}={v}" for k, v in self.params.items()]
        return ",".join(parts)

    def flat(self) -> dict[str, Any]:
        """The fields given (short keys C, S, D; the plugin's parameters beside them; the
        model only when not the default), as a sweep's ``sim.channel`` dict holds them: the
        default model never enters a run's key."""
        out: dict[str, Any] = {}
        for name in self.model_fields_set - {"params"}:
            if name != "model" or self.model != DEFAULT_MODEL:
                out[_SHORT.get(name, name)] = getattr(self, name)
        return {**dict(sorted(out.items())), **self.params}


def _rename(data: dict[str, Any], old: str, new: str, values: dict[str, str]) -> None:
    """Move ``data[old]`` (an old spelling, one of ``values``) to ``data[new]``."""
    if old not in data:
        return
    if new in data:
        raise InputError(f"give {new} or {old}, not both", field=old)
    value = data.pop(old)
    if value not in values:
        raise InputError(f"{old} must be one of {', '.join(values)}, got {value!r}", field=old)
    data[new] = values[value]


def _check_file_params(params: dict[str, ParamValue]) -> None:
    for key in params:
        if key not in _FILE_PARAMS:
            raise InputError(f"model file takes path and past_end, not {key!r}", field=key)
    if not isinstance(params.get("path"), str):
        raise InputError("model file needs path=<trace file .npz or .csv>", field="path")
    if params.get("past_end", "wrap") not in PAST_END_RULES:
        raise InputError(f"must be one of {', '.join(PAST_END_RULES)}", field="past_end")


def _input_error(exc: ValidationError) -> InputError:
    """The first error as an InputError naming its field (an InputError raised inside a
    validator is passed through unchanged)."""
    err = exc.errors()[0]
    inner = (err.get("ctx") or {}).get("error")
    if isinstance(inner, InputError):
        return inner
    name = str(err["loc"][0]) if err["loc"] else "channel"
    msg = err["msg"].removeprefix("Value error, ")
    ctx = err.get("ctx") or {}
    if err["type"] == "literal_error" and name != "model":
        msg = f"must be one of {', '.join(get_args(ChannelConfig.model_fields[name].annotation))}"
    elif err["type"] == "less_than_equal" and name != "sigma":
        msg = f"must be <= {ctx['le']} (a documented limit, docs/channel.md)"
    elif err["type"] in ("greater_than_equal", "less_than_equal"):
        msg = f"must be {'>=' if 'ge' in ctx else '<='} {ctx.get('ge', ctx.get('le'))}"
    return InputError(f"{name} {msg}, got {err.get('input')!r}", field=name)


def check_int(value: object, name: str, lo: int) -> None:
    """``value`` is an integer >= ``lo`` (else an :class:`InputError` naming ``name``)."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise InputError(f"{name} must be an integer, got {value!r}", field=name)
    if value < lo:
        raise InputError(f"{name} must be >= {lo}, got {value}", field=name)


# ---------------------------------------------------------------- spec strings

_SHORT = {"channels": "C", "select": "S", "interval": "D"}
_SPEC_KEYS = {
    "c": "channels",
    "channels": "channels",
    "s": "select",
    "select": "select",
    "d": "interval",
    "interval": "interval",
    "sigma": "sigma",
    "schedule": "schedule",
    "access": "access",
    "downlink": "downlink",
    "senders": "senders",
    "mode": "mode",
    "model": "model",
    "fallback": "fallback",
    "stale_after": "stale_after",
}
_KNOWN = "model, C, S, D, sigma, schedule, downlink, senders, fallback, stale_after"


def parse_channel_spec(spec: str) -> ChannelConfig:
    """Parse ``"C=60,S=2,D=2[,sigma=0.1][,schedule=fixed][,downlink=all][,senders=busy]
    [,fallback=local][,stale_after=N][,model=tdma]"``, or
    ``"model=package.module:attr[,key=value...]"`` for a plugin.

    Keys are case-insensitive; long names ``channels``, ``select``, ``interval`` work too,
    ``access=bernoulli|periodic`` is the old spelling of ``schedule=random|fixed`` and
    ``mode=`` of ``model=`` (its three ALOHA values). C is required for ``model=contention``
    (the default). Keys that are none of these are the parameters of a ``file`` or plugin
    model (values kept as text; the model's own validation converts them). Any bad key or
    value raises :class:`InputError` naming it, before any work is done.
    """
    values: dict[str, Any] = {}
    extra: dict[str, str] = {}
    for key, text in parse_pairs(spec):
        name = _SPEC_KEYS.get(key.lower())
        if (name or key) in values or key in extra:
            raise InputError(f"key {key!r} given twice", field=key)
        if name is None:
            extra[key] = text
        else:
            values[name] = _parse_value(name, key, text)
    model = values.get("model", values.get("mode", DEFAULT_MODEL))
    if extra and model in BUILTIN_MODELS and model != "file":
        key = next(iter(extra))
        raise InputError(f"unknown key {key!r} (known: {_KNOWN})", field=key)
    if "channels" not in values and model == "contention":
        raise InputError(f"channel spec {spec!r} lacks C=<channels>", field="C")
    return ChannelConfig(**values, **({"params": extra} if extra else {}))


def _parse_value(name: str, key: str, text: str) -> Any:
    if name in ("channels", "select", "interval", "stale_after"):
        try:
            return int(text)
        except ValueError:
            raise InputError(f"{key}={text!r} is not an integer", field=key) from None
    if name == "sigma":
        try:
            return float(text)
        except ValueError:
            raise InputError(f"{key}={text!r} is not a number", field=key) from None
    return text if name == "model" else text.lower()
