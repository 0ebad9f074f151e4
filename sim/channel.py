"""Contention-based multi-link ALOHA uplink (DESIGN section 8, the paper's Section 4).

K AGVs share C orthogonal channels. In a slot an AGV transmits (``schedule=random``: with
probability P_t = 1/D, independently per slot; ``fixed``: every D slots from a random
phase drawn once per AGV), picks S distinct channels uniformly and sends the same packet on
each. A copy is *good* when no other AGV used its channel in that slot and it is not lost to
an independent per-copy error sigma. The packet is received iff at least one copy is good.
No ACK, no retransmission. The paper's open readings are named options of
:class:`ChannelConfig` (``downlink``, ``schedule``, ``senders``, ``model``; in
:mod:`sim.channel_config`); see ``docs/channel.md`` for the sentence each comes from. Trace
generation is in :mod:`sim.trace`, the channel models that make an episode's trace in
:mod:`sim.channel_models`.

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

import numpy as np

from instances.errors import InputError
from sim.channel_config import (
    DOWNLINK_MODES,
    MAX_CHANNELS,
    MAX_INTERVAL,
    MAX_SELECT,
    SCHEDULES,
    ChannelConfig,
    parse_channel_spec,
)
from sim.channel_config import check_int as _check_int
from sim.trace import generate_trace, outcomes, pick_channels

__all__ = [
    "DOWNLINK_MODES",
    "MAX_CHANNELS",
    "MAX_INTERVAL",
    "MAX_SELECT",
    "SCHEDULES",
    "ChannelConfig",
    "generate_trace",
    "montecarlo",
    "p_success",
    "parse_channel_spec",
    "pick_channels",
    "throughput",
]

# ---------------------------------------------------------------- closed form


def p_success(cfg: ChannelConfig, n_agents: int) -> float:
    """P_success = sum_{i=1..S} (-1)^(i+1) C(S,i) (1-sigma)^i P_t q_i^(K-1),
    q_i = (1-P_t) + P_t C(C-i,S)/C(C,S): the probability that a given AGV transmits in a
    given slot *and* its packet is received (every AGV a sender: with ``senders=busy`` the
    idle AGVs are silent, so the closed form is a lower bound there). ``model=tdma``:
    P_t (1 - sigma^S); ``silent``: 0. Only the ALOHA family has a closed form here.

    The alternating sum can cancel catastrophically in floating point (S = C = 60 has terms
    near 1e15 summing to at most 1). It is summed in floats (q_i^(K-1) via log1p) when the
    sum of |terms| is within 1e6 of the result (about 1e-10 relative accuracy), else in
    exact rational arithmetic (sigma as its exact binary fraction).
    """
    _check_int(n_agents, "agents", 1)
    _aloha_only(cfg)
    if cfg.model == "silent":
        return 0.0
    if cfg.model == "tdma":  # contention-free: only the erasures
        return cfg.p_transmit * (1.0 - cfg.sigma**cfg.select)
    fast = _p_success_float(cfg, int(n_agents))
    if fast is not None:
        return fast
    return _p_success_exact(cfg, int(n_agents))


def _aloha_only(cfg: ChannelConfig) -> None:
    if not cfg.is_aloha:
        raise InputError(
            f"the closed form and Monte Carlo are for contention, tdma and silent, not {cfg.model}",
            field="model",
        )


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
    _aloha_only(cfg)
    if cfg.schedule == "random" or cfg.model != "contention":
        per_slot = generate_trace(cfg, n_agents, n_slots, rng).ok.mean(axis=1)
        return float(per_slot.mean()), float(per_slot.std(ddof=1) / math.sqrt(n_slots))
    reps = int(min(_MAX_REPLICATIONS, max(2, n_slots // cfg.interval)))
    length = n_slots // reps
    phases = rng.integers(cfg.interval, size=(reps, n_agents))
    ok, _ = outcomes(cfg, n_agents, reps * length, rng, phases, length)
    means = ok.reshape(reps, length * n_agents).mean(axis=1)
    return float(means.mean()), float(means.std(ddof=1) / math.sqrt(reps))
