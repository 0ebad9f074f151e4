"""Contention-based multi-link ALOHA uplink (DESIGN section 8, the paper's Section 4).

K AGVs share C orthogonal channels. In a slot an AGV transmits (``bernoulli``: with
probability P_t = 1/D, independently per slot; ``periodic``: every D slots from a random
phase drawn once per AGV), picks S distinct channels uniformly and sends the same packet on
each. A copy is *good* when no other AGV used its channel in that slot and it is not lost to
an independent per-copy error sigma. The packet is received iff at least one copy is good.
No ACK, no retransmission.

Closed form (inclusion-exclusion over which of the S copies are good)::

    P_success = sum_{i=1..S} (-1)^(i+1) C(S,i) (1-sigma)^i P_t q_i^(K-1)
    q_i       = (1-P_t) + P_t C(C-i,S) / C(C,S)
    eta       = K P_success

q_i is the probability that one other AGV leaves i given channels untouched: it is idle, or
it transmits and its S-subset avoids all i of them. The K-1 others act independently, and a
set of i copies is all good iff none of the others touches them (q_i^(K-1)) and none of the
i copies is erased ((1-sigma)^i). With sigma = 0 this is the paper's eq. (analyze).

For ``periodic`` access the same formula is the per-slot success probability averaged over
the phases: given that AGV a transmits in a slot, every other AGV's phase is independent and
uniform, so it transmits in that slot with probability 1/D. A single trace has its phases
fixed, so its realised rate scatters around the closed form more than a Bernoulli trace does
(the same phase groups meet every period); :func:`montecarlo` re-draws the phases per
replication to give an honest standard error.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from fractions import Fraction
from typing import Any, Literal

import numpy as np

from instances.errors import InputError
from sim.trace import ArrayTrace, PastEnd

Access = Literal["bernoulli", "periodic"]
Downlink = Literal["uplink_ok", "all"]

ACCESS_MODES: tuple[str, ...] = ("bernoulli", "periodic")
DOWNLINK_MODES: tuple[str, ...] = ("uplink_ok", "all")

# Floyd's sampler: duplicate check by comparisons up to this S, by a membership mask above.
_COMPARE_MAX_SELECT = 16
# Packet copies per chunk of slots: small enough to stay in cache (measured: 2e5 beats 2e6
# by 1.3-2.5x), large enough that per-chunk Python overhead is negligible.
_CHUNK_ELEMENTS = 200_000
_MAX_CHUNK_SLOTS = 4096


@dataclass(frozen=True)
class ChannelConfig:
    """A contention channel. ``downlink``: who hears the map broadcast in a slot
    (``uplink_ok``: the AGVs whose uplink got through in that slot; ``all``: every AGV)."""

    channels: int
    select: int = 1
    interval: int = 1
    sigma: float = 0.0
    access: Access = "bernoulli"
    downlink: Downlink = "uplink_ok"

    def __post_init__(self) -> None:
        _check_int(self.channels, "channels", 1)
        _check_int(self.select, "select", 1)
        _check_int(self.interval, "interval", 1)
        if self.select > self.channels:
            raise InputError(
                f"select S={self.select} exceeds channels C={self.channels}", field="select"
            )
        if isinstance(self.sigma, bool) or not isinstance(self.sigma, int | float):
            raise InputError(f"sigma must be a number, got {self.sigma!r}", field="sigma")
        if not 0.0 <= float(self.sigma) <= 1.0:
            raise InputError(f"sigma must be in [0, 1], got {self.sigma}", field="sigma")
        if self.access not in ACCESS_MODES:
            raise InputError(
                f"access must be one of {', '.join(ACCESS_MODES)}, got {self.access!r}",
                field="access",
            )
        if self.downlink not in DOWNLINK_MODES:
            raise InputError(
                f"downlink must be one of {', '.join(DOWNLINK_MODES)}, got {self.downlink!r}",
                field="downlink",
            )

    @property
    def p_transmit(self) -> float:
        """P_t = 1/D: per-slot transmit probability (``periodic``: long-run fraction)."""
        return 1.0 / self.interval

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def spec(self) -> str:
        """The canonical spec string, parseable by :func:`parse_channel_spec`."""
        return (
            f"C={self.channels},S={self.select},D={self.interval},sigma={self.sigma:g},"
            f"access={self.access},downlink={self.downlink}"
        )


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
    "access": "access",
    "downlink": "downlink",
}


def parse_channel_spec(spec: str) -> ChannelConfig:
    """Parse ``"C=60,S=2,D=2[,sigma=0.1][,access=periodic][,downlink=all]"``.

    Keys are case-insensitive; long names ``channels``, ``select``, ``interval`` work too.
    C is required; defaults S=1, D=1, sigma=0, access=bernoulli, downlink=uplink_ok.
    Any bad key or value raises :class:`InputError` naming it.
    """
    values: dict[str, Any] = {}
    for raw in spec.split(","):
        item = raw.strip()
        if not item:
            continue
        key, eq, text = item.partition("=")
        key, text = key.strip(), text.strip()
        if not eq or not text:
            raise InputError(f"expected key=value, got {item!r}", field=key or item)
        name = _SPEC_KEYS.get(key.lower())
        if name is None:
            known = "C, S, D, sigma, access, downlink"
            raise InputError(f"unknown key {key!r} (known: {known})", field=key)
        if name in values:
            raise InputError(f"key {key!r} given twice", field=key)
        values[name] = _parse_value(name, key, text)
    if "channels" not in values:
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
    given slot *and* its packet is received.

    The alternating sum can cancel catastrophically in floating point (S = C = 60 has terms
    near 1e15 summing to at most 1). It is summed in floats (q_i^(K-1) via log1p) when the
    sum of |terms| is within 1e6 of the result (about 1e-10 relative accuracy), else in
    exact rational arithmetic (sigma as its exact binary fraction).
    """
    _check_int(n_agents, "agents", 1)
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


# ---------------------------------------------------------------- trace generation


def generate_trace(
    cfg: ChannelConfig,
    n_agents: int,
    n_slots: int,
    rng: np.random.Generator,
    past_end: PastEnd = "wrap",
) -> ArrayTrace:
    """Seeded reception trace: ``ok[t, k]`` is True iff AGV k transmitted in slot t and the
    packet got through. An AGV that does not transmit has ``ok`` False.

    Prefix-consistent: with the same (cfg, n_agents) and generator state, a shorter trace is
    the first slots of a longer one (slots are made in whole chunks of a size fixed by cfg
    and n_agents; the last chunk is cut), so changing an episode's slot cap does not change
    its channel."""
    _check_int(n_agents, "agents", 1)
    _check_int(n_slots, "slots", 1)
    phases = rng.integers(cfg.interval, size=(1, n_agents)) if cfg.access == "periodic" else None
    return ArrayTrace(_outcomes(cfg, n_agents, n_slots, rng, phases, n_slots), past_end=past_end)


def chunk_slots(cfg: ChannelConfig, n_agents: int) -> int:
    """Slots per generation chunk: about _CHUNK_ELEMENTS packet copies (cache-sized)."""
    expected = max(1.0, n_agents * cfg.select * cfg.p_transmit)
    return int(min(_MAX_CHUNK_SLOTS, max(1, _CHUNK_ELEMENTS // expected)))


def _outcomes(
    cfg: ChannelConfig,
    n_agents: int,
    n_slots: int,
    rng: np.random.Generator,
    phases: np.ndarray | None,
    block: int,
) -> np.ndarray:
    """(n_slots, n_agents) outcomes. ``phases`` (B, K): periodic phases, row t // block used
    in slot t (B = 1: one draw for the whole trace)."""
    ok = np.zeros((n_slots, n_agents), dtype=bool)
    chunk = chunk_slots(cfg, n_agents)
    for start in range(0, n_slots, chunk):
        tx = _transmitters(cfg, n_agents, start, start + chunk, phases, block, rng)
        got = _receive(cfg, tx, rng)
        stop = min(n_slots, start + chunk)
        ok[start:stop] = got[: stop - start]
    return ok


def _transmitters(
    cfg: ChannelConfig,
    n_agents: int,
    start: int,
    stop: int,
    phases: np.ndarray | None,
    block: int,
    rng: np.random.Generator,
) -> np.ndarray:
    """(slots, agents) bool: who transmits. Periodic: slot t with (t + phase_k) % D == 0."""
    if phases is not None:
        t = np.arange(start, stop)
        rows = np.minimum(t // block, phases.shape[0] - 1)
        return ((t[:, None] + phases[rows]) % cfg.interval) == 0
    if cfg.interval == 1:
        return np.ones((stop - start, n_agents), dtype=bool)
    return rng.random((stop - start, n_agents)) < cfg.p_transmit


def _receive(cfg: ChannelConfig, tx: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Outcomes (same shape as ``tx``) of the transmissions ``tx``."""
    out = np.zeros(tx.shape, dtype=bool)
    flat = np.flatnonzero(tx)
    n = flat.size
    if n == 0:
        return out
    c = cfg.channels
    base = (flat // tx.shape[1]) * c  # slot * C: one bin per (slot, channel)
    keys = [base + ch for ch in pick_channels(n, c, cfg.select, rng)]
    users = np.bincount(np.concatenate(keys), minlength=tx.shape[0] * c)
    got = np.zeros(n, dtype=bool)
    for key in keys:
        good = users[key] == 1
        if cfg.sigma > 0.0:  # erasures drawn only for the collision-free copies
            free = np.flatnonzero(good)
            good[free] = rng.random(free.size) >= cfg.sigma
        got |= good
    out.reshape(-1)[flat[got]] = True
    return out


def pick_channels(n: int, c: int, s: int, rng: np.random.Generator) -> list[np.ndarray]:
    """s arrays of length n: row r's s channels are distinct, uniform over the s-subsets of
    0..c-1.

    Floyd's algorithm vectorised over rows: for j = c-s..c-1 draw t in [0, j]; take t unless
    the row already has it, else j. "Already has it" is s-1 comparisons for small s and a
    (n, c) membership mask for larger s (O(s) per row instead of O(s^2)); both consume the
    same random numbers, so they give identical channels."""
    if s == c:
        return [np.full(n, ch, dtype=np.int64) for ch in range(c)]
    cols: list[np.ndarray] = []
    if s <= _COMPARE_MAX_SELECT:
        for j in range(c - s, c):
            t = rng.integers(0, j + 1, size=n)
            if cols:
                taken = cols[0] == t
                for prev in cols[1:]:
                    taken |= prev == t
                t[taken] = j
            cols.append(t)
        return cols
    member = np.zeros(n * c, dtype=bool)
    row0 = np.arange(n, dtype=np.int64) * c
    for j in range(c - s, c):
        t = rng.integers(0, j + 1, size=n)
        t[member[row0 + t]] = j
        member[row0 + t] = True
        cols.append(t)
    return cols


# ---------------------------------------------------------------- Monte Carlo

# Periodic access: replications with fresh phases (at most this many) give the standard error.
_MAX_REPLICATIONS = 1000


def montecarlo(
    cfg: ChannelConfig, n_agents: int, n_slots: int, rng: np.random.Generator
) -> tuple[float, float]:
    """Estimate P_success (a given AGV, in a given slot, transmits and is received) and its
    standard error from ``n_slots`` simulated slots.

    Bernoulli: slots are i.i.d.; with X_t the fraction of AGVs received in slot t,
    p_hat = mean(X_t), stderr = sd(X_t)/sqrt(n_slots) (this keeps the within-slot
    correlation between AGVs). Periodic: slots sharing one phase draw are dependent, so the
    slots are split into R = min(1000, max(2, n_slots // D)) consecutive blocks, each with
    freshly drawn phases (independent replications); stderr = sd(block means)/sqrt(R).
    """
    _check_int(n_slots, "slots", 2)
    if cfg.access == "bernoulli":
        per_slot = generate_trace(cfg, n_agents, n_slots, rng).ok.mean(axis=1)
        return float(per_slot.mean()), float(per_slot.std(ddof=1) / math.sqrt(n_slots))
    reps = int(min(_MAX_REPLICATIONS, max(2, n_slots // cfg.interval)))
    length = n_slots // reps
    phases = rng.integers(cfg.interval, size=(reps, n_agents))
    ok = _outcomes(cfg, n_agents, reps * length, rng, phases, length)
    means = ok.reshape(reps, length * n_agents).mean(axis=1)
    return float(means.mean()), float(means.std(ddof=1) / math.sqrt(reps))
