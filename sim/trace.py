"""Reception traces: per slot and AGV, whether the uplink got through; and their generation.

The channel does not depend on where the AGVs are, so one seeded run of it is a boolean
``(slots, agents)`` array, replayable under every scheduler (common random numbers). With
``senders=busy`` it does depend on who holds a task; the trace then keeps its random draws
(who is scheduled, on which channels, which copies are erased) and resolves each slot among
the AGVs that actually send (:meth:`DrawnTrace.uplink_among`). The draws never depend on the
floor, so the channel's randomness is still the same under every scheduler.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal, Protocol

import numpy as np

from sim.channel_config import ChannelConfig, check_int

PastEnd = Literal["wrap", "lost", "error"]

# Floyd's sampler: duplicate check by comparisons up to this S, by a membership mask above.
_COMPARE_MAX_SELECT = 16
# Packet copies per chunk of slots: small enough to stay in cache (measured: 2e5 beats 2e6
# by 1.3-2.5x), large enough that per-chunk Python overhead is negligible.
_CHUNK_ELEMENTS = 200_000
_MAX_CHUNK_SLOTS = 4096
# Membership-mask cells per block of rows: bounds the mask's memory whatever C is.
_MASK_CELLS = 1 << 22


class ReceptionTrace(Protocol):
    """Uplink outcomes: ``uplink(slot)`` is a bool array of length ``n_agents``."""

    @property
    def n_agents(self) -> int: ...

    def uplink(self, slot: int) -> np.ndarray: ...


@dataclass(frozen=True)
class IdealTrace:
    """Every uplink in every slot gets through."""

    n_agents: int

    def uplink(self, slot: int) -> np.ndarray:
        return np.ones(self.n_agents, dtype=bool)

    def sent(self, slot: int) -> np.ndarray:
        return np.ones(self.n_agents, dtype=bool)


@dataclass(frozen=True, eq=False)
class ArrayTrace:
    """A recorded trace. Past its last slot: ``wrap`` replays from slot 0, ``lost`` reports
    every uplink lost, ``error`` raises (so a too-short trace cannot pass silently).
    ``tx`` (optional, same shape): who transmitted; a file that only records receptions has
    none, and then only the received uplinks are known attempts."""

    ok: np.ndarray
    past_end: PastEnd = "wrap"
    tx: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.ok.ndim != 2 or self.ok.dtype != np.bool_:
            raise ValueError("trace must be a 2-D bool array (slots, agents)")
        if self.ok.shape[0] == 0:
            raise ValueError("trace has no slots")
        if self.tx is not None and self.tx.shape != self.ok.shape:
            raise ValueError("tx must have the shape of ok")
        self.ok.setflags(write=False)

    @property
    def n_agents(self) -> int:
        return int(self.ok.shape[1])

    @property
    def n_slots(self) -> int:
        return int(self.ok.shape[0])

    def _row(self, slot: int) -> int | None:
        """The stored row of ``slot`` (None: every uplink lost)."""
        if slot < self.n_slots:
            return slot
        if self.past_end == "wrap":
            return slot % self.n_slots
        if self.past_end == "lost":
            return None
        raise IndexError(f"trace has {self.n_slots} slots; slot {slot} requested")

    def uplink(self, slot: int) -> np.ndarray:
        row = self._row(slot)
        return np.zeros(self.n_agents, dtype=bool) if row is None else self.ok[row]

    def sent(self, slot: int) -> np.ndarray:
        row = self._row(slot)
        if row is None:
            return np.zeros(self.n_agents, dtype=bool)
        return self.ok[row] if self.tx is None else self.tx[row]


@dataclass(frozen=True, eq=False)
class Draws:
    """The random draws of every scheduled transmission, slot-major: transmission i is AGV
    ``agent[i]`` in a slot s with ``start[s] <= i < start[s + 1]``, on channels
    ``chans[i]`` (None: contention-free), copies ``erased[i]`` (None: no erasures)."""

    start: np.ndarray
    agent: np.ndarray
    chans: np.ndarray | None
    erased: np.ndarray | None
    channels: int


@dataclass(frozen=True, eq=False)
class DrawnTrace(ArrayTrace):
    """A generated trace that can resolve a slot among a subset of senders (``senders=busy``).
    ``ok``/``tx`` are the outcomes with every AGV sending; ``uplink_among`` re-resolves the
    collisions using only the given AGVs' transmissions (same draws)."""

    draws: Draws | None = None

    def uplink_among(self, slot: int, active: np.ndarray) -> np.ndarray:
        row = self._row(slot)
        out = np.zeros(self.n_agents, dtype=bool)
        d = self.draws
        if row is None or d is None:
            return out
        lo, hi = int(d.start[row]), int(d.start[row + 1])
        who = d.agent[lo:hi]
        keep = active[who]
        who = who[keep]
        if who.size == 0:
            return out
        good = np.ones((who.size, 1), dtype=bool)
        if d.chans is not None:
            ch = d.chans[lo:hi][keep].astype(np.int64)
            good = _users(ch.ravel(), d.channels).reshape(ch.shape) == 1
        if d.erased is not None:
            good = good & ~d.erased[lo:hi][keep]
        out[who] = good.any(axis=1)
        return out


@dataclass(eq=False)
class UplinkGate:
    """What the comm scheme reads as its trace: ``trace`` restricted, with ``busy_only``, to
    the AGVs the episode marked as senders for the slot (:meth:`set_senders`), and every
    uplink attempt appended to ``log`` (when it is a list) as
    ``{"t": slot, "event": "uplink", "agv": k, "ok": bool}``."""

    trace: ReceptionTrace
    busy_only: bool = False
    log: list[dict[str, Any]] | None = None
    senders: np.ndarray | None = field(default=None, repr=False)

    @property
    def n_agents(self) -> int:
        return self.trace.n_agents

    def set_senders(self, mask: np.ndarray) -> None:
        self.senders = mask

    def uplink(self, slot: int) -> np.ndarray:
        tr = self.trace
        gate = self.senders if self.busy_only else None
        sent_fn = getattr(tr, "sent", None)
        sent = np.asarray(sent_fn(slot) if sent_fn else tr.uplink(slot), dtype=bool)
        if gate is None:
            ok = np.asarray(tr.uplink(slot), dtype=bool)
        elif isinstance(tr, DrawnTrace):
            ok, sent = tr.uplink_among(slot, gate), sent & gate
        else:  # a recorded trace cannot be re-resolved: a silent AGV's uplink is lost
            ok, sent = np.asarray(tr.uplink(slot), dtype=bool) & gate, sent & gate
        if self.log is not None:
            for k in np.flatnonzero(sent | ok).tolist():
                self.log.append({"t": slot, "event": "uplink", "agv": k, "ok": bool(ok[k])})
        return ok


def independent_error_trace(
    n_agents: int, n_slots: int, sigma: float, select: int, rng: np.random.Generator
) -> ArrayTrace:
    """No contention, per-copy loss ``sigma`` on ``select`` copies: P(ok) = 1 - sigma**select."""
    if not 0.0 <= sigma <= 1.0:
        raise ValueError(f"sigma must be in [0, 1], got {sigma}")
    if select < 1:
        raise ValueError(f"select must be >= 1, got {select}")
    lost = rng.random((n_slots, n_agents, select)) < sigma
    return ArrayTrace(np.asarray(~lost.all(axis=2), dtype=bool))


# ---------------------------------------------------------------- generation


def generate_trace(
    cfg: ChannelConfig,
    n_agents: int,
    n_slots: int,
    rng: np.random.Generator,
    past_end: PastEnd = "wrap",
) -> DrawnTrace:
    """Seeded reception trace: ``ok[t, k]`` is True iff AGV k transmitted in slot t and the
    packet got through (``tx[t, k]``: it transmitted). With ``cfg.senders == "busy"`` the
    trace keeps its draws so that :class:`UplinkGate` can resolve each slot among the busy
    AGVs.

    Prefix-consistent: with the same (cfg, n_agents) and generator state, a shorter trace is
    the first slots of a longer one (slots are made in whole chunks of a size fixed by cfg
    and n_agents; the last chunk is cut), so changing an episode's slot cap does not change
    its channel."""
    check_int(n_agents, "agents", 1)
    check_int(n_slots, "slots", 1)
    phases = schedule_phases(cfg, n_agents, rng)
    keep: list[tuple[np.ndarray, ...]] | None = [] if cfg.senders == "busy" else None
    ok, tx = outcomes(cfg, n_agents, n_slots, rng, phases, n_slots, keep)
    draws = _join_draws(keep, cfg, n_slots, n_agents) if keep is not None else None
    return DrawnTrace(ok, past_end=past_end, tx=tx, draws=draws)


def schedule_phases(
    cfg: ChannelConfig, n_agents: int, rng: np.random.Generator
) -> np.ndarray | None:
    """(1, K) offsets of the periodic schedules: tdma spreads the AGVs evenly (k mod D),
    ``schedule=fixed`` draws one uniformly per AGV, ``random`` has none."""
    if cfg.model == "tdma":
        return (np.arange(n_agents) % cfg.interval)[None, :]
    if cfg.schedule == "fixed" and cfg.model == "contention":
        return rng.integers(cfg.interval, size=(1, n_agents))
    return None


def chunk_slots(cfg: ChannelConfig, n_agents: int) -> int:
    """Slots per generation chunk: about _CHUNK_ELEMENTS packet copies (cache-sized)."""
    expected = max(1.0, n_agents * cfg.select * cfg.p_transmit)
    return int(min(_MAX_CHUNK_SLOTS, max(1, _CHUNK_ELEMENTS // expected)))


def outcomes(
    cfg: ChannelConfig,
    n_agents: int,
    n_slots: int,
    rng: np.random.Generator,
    phases: np.ndarray | None,
    block: int,
    keep: list[tuple[np.ndarray, ...]] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(ok, tx), each (n_slots, n_agents). ``phases`` (B, K): periodic phases, row t // block
    used in slot t (B = 1: one draw for the whole trace). ``keep``: a list that receives each
    chunk's draws (flat (slot, agent) index, channels, erasures)."""
    ok = np.zeros((n_slots, n_agents), dtype=bool)
    txs = np.zeros((n_slots, n_agents), dtype=bool)
    if cfg.model == "silent":
        return ok, txs
    chunk = chunk_slots(cfg, n_agents)
    for start in range(0, n_slots, chunk):
        tx = _transmitters(cfg, n_agents, start, start + chunk, phases, block, rng)
        got, draws = _receive(cfg, tx, rng, keep is not None)
        stop = min(n_slots, start + chunk)
        ok[start:stop] = got[: stop - start]
        txs[start:stop] = tx[: stop - start]
        if keep is not None:
            flat, chans, erased = draws
            cut = flat < (stop - start) * n_agents
            keep.append((flat[cut] + start * n_agents, *(x[cut] for x in (chans, erased))))
    return ok, txs


def _join_draws(
    keep: list[tuple[np.ndarray, ...]], cfg: ChannelConfig, n_slots: int, n_agents: int
) -> Draws:
    flat = np.concatenate([k[0] for k in keep])  # sorted: row-major within ascending chunks
    start = np.searchsorted(flat // n_agents, np.arange(n_slots + 1))
    chans = np.concatenate([k[1] for k in keep]) if cfg.model == "contention" else None
    erased = np.concatenate([k[2] for k in keep]) if cfg.sigma > 0 else None
    return Draws(start, (flat % n_agents).astype(np.int64), chans, erased, cfg.channels)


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


def _receive(
    cfg: ChannelConfig, tx: np.ndarray, rng: np.random.Generator, keep: bool = False
) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
    """Outcomes (same shape as ``tx``) of the transmissions ``tx``; with ``keep`` also the
    draws: flat indices of the transmissions, their channels (n, S) and erased copies (n, S).
    Copies are laid out (S, n) while resolving: each copy's row is contiguous."""
    out = np.zeros(tx.shape, dtype=bool)
    flat = np.flatnonzero(tx)
    n, s = flat.size, cfg.select
    cols: list[np.ndarray] = []
    if cfg.model == "contention":
        cols = pick_channels(n, cfg.channels, s, rng)
        base = (flat // tx.shape[1]) * cfg.channels  # slot * C: one bin per (slot, channel)
        users = _users(np.concatenate([base + ch for ch in cols]), tx.shape[0] * cfg.channels)
        good = (users == 1).reshape(s, n)
    else:  # tdma: each AGV owns its slot, no collisions
        good = np.ones((s, n), dtype=bool)
    erased = None
    if cfg.sigma > 0.0 and keep:
        # Erasures for every copy, so a slot can be re-resolved among fewer senders with the
        # same draws (senders=busy).
        erased = rng.random((s, n)) < cfg.sigma
        good &= ~erased
    elif cfg.sigma > 0.0:  # only the collision-free copies need one (measured 1.3x faster)
        free = np.flatnonzero(good)
        good.reshape(-1)[free] = rng.random(free.size) >= cfg.sigma
    out.reshape(-1)[flat[good.any(axis=0)]] = True
    if not keep:
        return out, ()
    chans = np.stack(cols, axis=1).astype(np.int16) if cols else np.zeros((n, s), np.int16)
    lost = erased.T if erased is not None else np.zeros((n, s), dtype=bool)
    return out, (flat, chans, lost)


def _users(keys: np.ndarray, n_bins: int) -> np.ndarray:
    """How many copies share each key's bin. A bincount when the bins are few, else a sort
    (same counts), so the cost never grows with C."""
    if keys.size == 0:
        return np.zeros(0, dtype=np.int64)
    if n_bins <= 8 * keys.size + 4096:
        return np.bincount(keys, minlength=n_bins)[keys]
    _, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
    return counts[inverse]


def pick_channels(n: int, c: int, s: int, rng: np.random.Generator) -> list[np.ndarray]:
    """s arrays of length n: row r's s channels are distinct, uniform over the s-subsets of
    0..c-1.

    Floyd's algorithm vectorised over rows: for j = c-s..c-1 draw t in [0, j]; take t unless
    the row already has it, else j. "Already has it" is s-1 comparisons for small s and a
    membership mask for larger s (O(s) per row instead of O(s^2); made in row blocks so its
    memory is bounded whatever C is); both consume the same random numbers, so they give
    identical channels."""
    if s == c:
        return [np.full(n, ch, dtype=np.int64) for ch in range(c)]
    draws = [rng.integers(0, j + 1, size=n) for j in range(c - s, c)]
    if s <= _COMPARE_MAX_SELECT:
        cols: list[np.ndarray] = []
        for j, t in zip(range(c - s, c), draws, strict=True):
            if cols:
                taken = cols[0] == t
                for prev in cols[1:]:
                    taken |= prev == t
                t[taken] = j
            cols.append(t)
        return cols
    rows = max(1, _MASK_CELLS // c)
    for lo in range(0, n, rows):
        hi = min(n, lo + rows)
        member = np.zeros((hi - lo) * c, dtype=bool)
        row0 = np.arange(hi - lo, dtype=np.int64) * c
        for j, t in zip(range(c - s, c), draws, strict=True):
            part = t[lo:hi]
            part[member[row0 + part]] = j
            member[row0 + part] = True
    return draws
