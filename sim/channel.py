"""Contention-based multi-link ALOHA uplink (DESIGN section 8, the paper's Section 4).

K AGVs share C orthogonal channels. In a slot an AGV transmits (``schedule=random``: with
probability P_t = 1/D, independently per slot; ``fixed``: every D slots from a random
phase drawn once per AGV), picks S distinct channels uniformly and sends the same packet on
each. A copy is *good* when no other AGV used its channel in that slot and it is not lost to
an independent per-copy error sigma. The packet is received iff at least one copy is good.
No ACK, no retransmission. The paper's open readings are named options of
:class:`ChannelConfig` (``downlink``, ``schedule``, ``senders``, ``mode``); see
``docs/channel.md`` for the sentence each comes from. Trace generation is in
:mod:`sim.trace`.

Closed form (inclusion-exclusion over which of the S copies are good)::

    P_success = sum_{i=1..S} (-1)^(i+1) C(S,i) (1-sigma)^i P_t q_i^(K-1)
    q_i       = (1-P_t) + P_t C(C-i,S) / C(C,S)
    eta       = K P_success

q_i is the probability that one other AGV leaves i given channels untouched: it is idle, or
it transmits and its S-subset avoids all i of them. The K-1 others act independently, and a
set of i copies is all good iff none of the others touches them (q_i^(K-1)) and none of the
i copies is erased ((1-sigma)^i). With sigma = 0 this is the paper's eq. (analyze).

For ``fixed`` schedules the same formula is the per-slot success probability averaged over
the phases: given that AGV a transmits in a slot, every other AGV's phase is independent and
uniform, so it transmits in that slot with probability 1/D. A single trace has its phases
fixed, so its realised rate scatters around the closed form more than a random-schedule
trace does; :func:`montecarlo` re-draws the phases per replication to give an honest
standard error.
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from instances.errors import InputError
from instances.spec import parse_pairs
from sim.trace import generate_trace, outcomes, pick_channels

__all__ = [
    "ChannelConfig",
    "generate_trace",
    "montecarlo",
    "p_success",
    "parse_channel_spec",
    "pick_channels",
    "throughput",
]

Schedule = Literal["random", "fixed"]
Downlink = Literal["uplink_ok", "all"]
Senders = Literal["all", "busy"]
Mode = Literal["contention", "tdma", "silent"]

SCHEDULES: tuple[str, ...] = ("random", "fixed")
DOWNLINK_MODES: tuple[str, ...] = ("uplink_ok", "all")
# Older spellings, accepted on input: DESIGN's access=bernoulli|periodic, and the hyphen.
_LEGACY_SCHEDULE = {"bernoulli": "random", "periodic": "fixed"}
_SPELLINGS = {"uplink-ok": "uplink_ok"}

# Documented limits (docs/channel.md). Generation costs O(copies) whatever C is, but the
# closed form's exact path is O(S) big rationals of size ~S log C per factor, and a phase or
# a channel index must fit numpy's int64; these bounds are far above any setting of the
# paper (C <= 60, S <= 30, D <= 50) and keep every call cheap.
MAX_CHANNELS = 10_000
MAX_SELECT = 64
MAX_INTERVAL = 1_000_000

# Positional order of the constructor (kept from the dataclass this model replaced).
_POSITIONAL = ("channels", "select", "interval", "sigma", "schedule", "downlink")


class ChannelConfig(BaseModel):
    """One uplink channel and the reading of each point the paper leaves open. Validated on
    construction; any bad value raises :class:`InputError` naming the field."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    channels: int = Field(
        default=1, ge=1, le=MAX_CHANNELS, description="C: orthogonal channels (RRUs) shared."
    )
    select: int = Field(
        default=1, ge=1, le=MAX_SELECT, description="S: distinct channels a packet is copied on."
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
    mode: Mode = Field(
        default="contention",
        description="contention: multi-link ALOHA; tdma: contention-free delivery every D "
        "slots (a perfect schedule, a reference band); silent: no uplink ever succeeds.",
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
        """Old field name ``access`` (bernoulli|periodic) and ``uplink-ok`` are accepted."""
        if not isinstance(data, dict):
            return data
        data = dict(data)
        if "access" in data:
            if "schedule" in data:
                raise InputError("give schedule or access, not both", field="access")
            access = data.pop("access")
            if access not in _LEGACY_SCHEDULE:
                raise InputError(
                    f"access must be bernoulli or periodic, got {access!r}", field="access"
                )
            data["schedule"] = _LEGACY_SCHEDULE[access]
        for key in ("schedule", "downlink"):
            value = data.get(key)
            if isinstance(value, str):
                data[key] = _LEGACY_SCHEDULE.get(value, _SPELLINGS.get(value, value))
        return data

    @field_validator("channels", "select", "interval", mode="before")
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
    def _select_fits(self) -> ChannelConfig:
        if self.select > self.channels:
            raise InputError(
                f"select S={self.select} exceeds channels C={self.channels}", field="select"
            )
        return self

    @property
    def p_transmit(self) -> float:
        """P_t = 1/D: per-slot transmit probability (``fixed``: long-run fraction)."""
        return 1.0 / self.interval

    def to_dict(self) -> dict[str, Any]:
        return self.model_dump()

    def spec(self) -> str:
        """The canonical spec string, parseable by :func:`parse_channel_spec`."""
        return (
            f"C={self.channels},S={self.select},D={self.interval},sigma={self.sigma:g},"
            f"schedule={self.schedule},downlink={self.downlink},senders={self.senders},"
            f"mode={self.mode}"
        )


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
    if err["type"] == "literal_error":
        msg = f"must be one of {', '.join(_choices(name))}"
    elif err["type"] == "less_than_equal" and name != "sigma":
        msg = f"must be <= {ctx['le']} (a documented limit, docs/channel.md)"
    elif err["type"] in ("greater_than_equal", "less_than_equal"):
        msg = f"must be {'>=' if 'ge' in ctx else '<='} {ctx.get('ge', ctx.get('le'))}"
    return InputError(f"{name} {msg}, got {err.get('input')!r}", field=name)


def _choices(name: str) -> tuple[str, ...]:
    from typing import get_args

    return get_args(ChannelConfig.model_fields[name].annotation)


def _check_int(value: object, name: str, lo: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise InputError(f"{name} must be an integer, got {value!r}", field=name)
    if value < lo:
        raise InputError(f"{name} must be >= {lo}, got {value}", field=name)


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
}
_KNOWN = "C, S, D, sigma, schedule, downlink, senders, mode"


def parse_channel_spec(spec: str) -> ChannelConfig:
    """Parse ``"C=60,S=2,D=2[,sigma=0.1][,schedule=fixed][,downlink=all][,senders=busy]
    [,mode=tdma]"``.

    Keys are case-insensitive; long names ``channels``, ``select``, ``interval`` work too,
    and ``access=bernoulli|periodic`` is the old spelling of ``schedule=random|fixed``.
    C is required for ``mode=contention`` (the default); tdma and silent do not use it.
    Defaults as in :class:`ChannelConfig`. Any bad key or value raises :class:`InputError`
    naming it, before any work is done.
    """
    values: dict[str, Any] = {}
    for key, text in parse_pairs(spec):
        name = _SPEC_KEYS.get(key.lower())
        if name is None:
            raise InputError(f"unknown key {key!r} (known: {_KNOWN})", field=key)
        if name in values:
            raise InputError(f"key {key!r} given twice", field=key)
        values[name] = _parse_value(name, key, text)
    if "channels" not in values and values.get("mode", "contention") == "contention":
        raise InputError(f"channel spec {spec!r} lacks C=<channels>", field="C")
    return ChannelConfig(**values)


def _parse_value(name: str, key: str, text: str) -> Any:
    if name in ("channels", "select", "interval"):
        try:
            return int(text)
        except ValueError:
            raise InputError(f"{key}={text!r} is not an integer", field=key) from None
    if name == "sigma":
        try:
            return float(text)
        except ValueError:
            raise InputError(f"{key}={text!r} is not a number", field=key) from None
    return text.lower()


# ---------------------------------------------------------------- closed form


def p_success(cfg: ChannelConfig, n_agents: int) -> float:
    """P_success = sum_{i=1..S} (-1)^(i+1) C(S,i) (1-sigma)^i P_t q_i^(K-1),
    q_i = (1-P_t) + P_t C(C-i,S)/C(C,S): the probability that a given AGV transmits in a
    given slot *and* its packet is received (every AGV a sender: with ``senders=busy`` the
    idle AGVs are silent, so the closed form is a lower bound there). ``mode=tdma``:
    P_t (1 - sigma^S); ``silent``: 0.

    The alternating sum can cancel catastrophically in floating point (S = C = 60 has terms
    near 1e15 summing to at most 1). It is summed in floats (q_i^(K-1) via log1p) when the
    sum of |terms| is within 1e6 of the result (about 1e-10 relative accuracy), else in
    exact rational arithmetic (sigma as its exact binary fraction).
    """
    _check_int(n_agents, "agents", 1)
    if cfg.mode == "silent":
        return 0.0
    if cfg.mode == "tdma":  # contention-free: only the erasures
        return cfg.p_transmit * (1.0 - cfg.sigma**cfg.select)
    fast = _p_success_float(cfg, int(n_agents))
    if fast is not None:
        return fast
    return _p_success_exact(cfg, int(n_agents))


def _p_success_float(cfg: ChannelConfig, k: int) -> float | None:
    c, s, pt = cfg.channels, cfg.select, 1.0 / cfg.interval
    total_sets = math.comb(c, s)
    acc = mag = 0.0
    for i in range(1, s + 1):
        miss = pt * (1.0 - math.comb(c - i, s) / total_sets)  # 1 - q_i, without cancellation
        if k == 1:
            q_pow = 1.0
        elif miss >= 1.0:
            q_pow = 0.0
        else:
            q_pow = math.exp((k - 1) * math.log1p(-miss))
        term = math.comb(s, i) * (1.0 - cfg.sigma) ** i * q_pow
        acc += term if i % 2 else -term
        mag += term
    if mag == 0.0:
        return 0.0
    if acc <= 0.0 or mag > 1e6 * acc:
        return None
    return pt * acc


def _p_success_exact(cfg: ChannelConfig, k: int) -> float:
    c, s = cfg.channels, cfg.select
    pt = Fraction(1, cfg.interval)
    keep = 1 - Fraction(cfg.sigma)
    total_sets = math.comb(c, s)
    acc = Fraction(0)
    for i in range(1, s + 1):
        q = (1 - pt) + pt * Fraction(math.comb(c - i, s), total_sets)
        acc += (-1) ** (i + 1) * math.comb(s, i) * keep**i * q ** (k - 1)
    return float(pt * acc)


def throughput(cfg: ChannelConfig, n_agents: int) -> float:
    """eta = K * P_success: expected packets received per slot (paper eq. (analyze1))."""
    return int(n_agents) * p_success(cfg, n_agents)


# ---------------------------------------------------------------- Monte Carlo

# Fixed schedules: replications with fresh phases (at most this many) give the standard error.
_MAX_REPLICATIONS = 1000


def montecarlo(
    cfg: ChannelConfig, n_agents: int, n_slots: int, rng: np.random.Generator
) -> tuple[float, float]:
    """Estimate P_success (a given AGV, in a given slot, transmits and is received) and its
    standard error from ``n_slots`` simulated slots.

    Random schedule (and tdma, silent): slots are i.i.d.; with X_t the fraction of AGVs
    received in slot t, p_hat = mean(X_t), stderr = sd(X_t)/sqrt(n_slots) (this keeps the
    within-slot correlation between AGVs). Fixed schedule: slots sharing one phase draw are
    dependent, so the slots are split into R = min(1000, max(2, n_slots // D)) consecutive
    blocks, each with freshly drawn phases (independent replications);
    stderr = sd(block means)/sqrt(R).
    """
    _check_int(n_slots, "slots", 2)
    if cfg.schedule == "random" or cfg.mode != "contention":
        per_slot = generate_trace(cfg, n_agents, n_slots, rng).ok.mean(axis=1)
        return float(per_slot.mean()), float(per_slot.std(ddof=1) / math.sqrt(n_slots))
    reps = int(min(_MAX_REPLICATIONS, max(2, n_slots // cfg.interval)))
    length = n_slots // reps
    phases = rng.integers(cfg.interval, size=(reps, n_agents))
    ok, _ = outcomes(cfg, n_agents, reps * length, rng, phases, length)
    means = ok.reshape(reps, length * n_agents).mean(axis=1)
    return float(means.mean()), float(means.std(ddof=1) / math.sqrt(reps))
