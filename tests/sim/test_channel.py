"""Channel model: config checks, closed-form special cases, generator vs closed form."""

from __future__ import annotations

import math
from collections import Counter
from itertools import combinations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from instances.errors import InputError
from sim.channel import (
    ChannelConfig,
    generate_trace,
    montecarlo,
    p_success,
    parse_channel_spec,
    pick_channels,
    throughput,
)

# ---------------------------------------------------------------- config and spec


def test_parse_full_spec() -> None:
    cfg = parse_channel_spec("C=60,S=2,D=2,sigma=0.1,access=periodic,downlink=all")
    assert cfg == ChannelConfig(60, 2, 2, 0.1, "periodic", "all")


def test_parse_defaults_and_long_names() -> None:
    assert parse_channel_spec("channels=5, interval=3") == ChannelConfig(5, 1, 3)
    assert parse_channel_spec("c=1") == ChannelConfig(1, 1, 1, 0.0, "bernoulli", "uplink_ok")


def test_spec_round_trip() -> None:
    cfg = ChannelConfig(7, 3, 4, 0.25, "periodic", "all")
    assert parse_channel_spec(cfg.spec()) == cfg


@pytest.mark.parametrize(
    ("spec", "field"),
    [
        ("C=60,S=x,D=2", "S"),
        ("C=60,S=2,D=2,foo=1", "foo"),
        ("C=60,S=2,D", "D"),
        ("S=2,D=2", "C"),
        ("C=60,S=2,D=2,sigma=abc", "sigma"),
        ("C=60,S=2,S=3", "S"),
        ("C=2,S=3", "select"),
        ("C=0", "channels"),
        ("C=4,D=0", "interval"),
        ("C=4,sigma=1.5", "sigma"),
        ("C=4,access=poisson", "access"),
        ("C=4,downlink=some", "downlink"),
        # limits and readings (docs/channel.md)
        ("C=99999999999999999999", "channels"),
        ("C=1000000,S=2", "channels"),
        ("C=100000", "channels"),
        ("C=100,S=65", "select"),
        ("C=4,D=2000000", "interval"),
        ("C=4,senders=some", "senders"),
        ("C=4,mode=csma", "mode"),
        ("C=4,schedule=poisson", "schedule"),
        # channel models and their parameters (sim.channel_models)
        ("model=ideal,C=4", "channels"),
        ("model=independent,D=2", "interval"),
        ("model=independent,colour=red", "colour"),
        ("C=4,colour=red", "colour"),
        ("model=file", "path"),
        ("model=file,path=x.npz,past_end=loop", "past_end"),
        ("model=file,path=x.npz,speed=2", "speed"),
        ("model=not a name", "model"),
        ("model=tdma,mode=tdma", "mode"),
        ("mode=mypkg:Chan", "mode"),
        ("model=mypkg:Chan,C=3", "channels"),
    ],
)
def test_bad_spec_names_the_key(spec: str, field: str) -> None:
    """Every bad spec: the grammar, the limits and readings, the models."""
    with pytest.raises(InputError) as e:
        parse_channel_spec(spec)
    assert e.value.field == field
    assert field in e.value.one_line()


def test_config_rejects_non_integers() -> None:
    with pytest.raises(InputError):
        ChannelConfig(2.5)  # type: ignore[arg-type]
    with pytest.raises(InputError):
        ChannelConfig(4, True)


# ---------------------------------------------------------------- closed form


@pytest.mark.parametrize("d", [1, 2, 5, 10])
@pytest.mark.parametrize("k", [1, 2, 7, 30, 100])
def test_single_channel_is_slotted_aloha(d: int, k: int) -> None:
    p = 1.0 / d
    assert throughput(ChannelConfig(1, 1, d), k) == pytest.approx(k * p * (1 - p) ** (k - 1))


@pytest.mark.parametrize(("c", "s"), [(1, 1), (4, 2), (60, 3), (60, 60), (10, 7)])
@pytest.mark.parametrize("sigma", [0.0, 0.1, 0.5, 1.0])
def test_single_agv_only_loses_to_errors(c: int, s: int, sigma: float) -> None:
    for d in (1, 3):
        cfg = ChannelConfig(c, s, d, sigma)
        assert p_success(cfg, 1) == pytest.approx((1 / d) * (1 - sigma**s), rel=1e-12, abs=1e-300)


@pytest.mark.parametrize("sigma", [0.0, 0.2])
@pytest.mark.parametrize("c", [1, 3, 60])
def test_all_channels_selected(c: int, sigma: float) -> None:
    """S = C: any other transmitter collides on every channel, so success needs every other
    AGV idle: P_t (1-P_t)^(K-1) (1 - sigma^C)."""
    for k, d in [(1, 2), (5, 2), (20, 4)]:
        pt = 1 / d
        expect = pt * (1 - pt) ** (k - 1) * (1 - sigma**c)
        assert p_success(ChannelConfig(c, c, d, sigma), k) == pytest.approx(expect, rel=1e-12)


def _brute_force(c: int, s: int, d: int, sigma: float, k: int) -> float:
    """Exact P_success by enumerating the other AGVs' choices (tiny cases only)."""
    pt = 1 / d
    subsets = list(combinations(range(c), s))
    mine = subsets[0]  # by symmetry
    # Distribution of the set of channels used by the others: {channel set: probability}.
    used: dict[frozenset[int], float] = {frozenset(): 1.0}
    for _ in range(k - 1):
        nxt: dict[frozenset[int], float] = {}
        for u, w in used.items():
            nxt[u] = nxt.get(u, 0.0) + w * (1 - pt)
            for sub in subsets:
                key = u | frozenset(sub)
                nxt[key] = nxt.get(key, 0.0) + w * pt / len(subsets)
        used = nxt
    total = 0.0
    for u, w in used.items():
        free = sum(1 for ch in mine if ch not in u)
        total += w * (1 - sigma**free)
    return pt * total


@pytest.mark.parametrize(
    ("c", "s", "d", "sigma", "k"),
    [(3, 2, 2, 0.0, 3), (4, 2, 3, 0.3, 3), (4, 3, 2, 0.1, 4), (5, 2, 1, 0.0, 3), (2, 1, 2, 0.5, 4)],
)
def test_closed_form_matches_enumeration(c: int, s: int, d: int, sigma: float, k: int) -> None:
    assert p_success(ChannelConfig(c, s, d, sigma), k) == pytest.approx(
        _brute_force(c, s, d, sigma, k), rel=1e-9
    )


def test_closed_form_is_a_probability_for_large_select() -> None:
    """Exact arithmetic: no cancellation garbage at S = 30 of C = 60."""
    for k in (2, 10, 80):
        p = p_success(ChannelConfig(60, 30, 2, 0.1), k)
        assert 0.0 <= p <= 0.5


# ---------------------------------------------------------------- generator


@pytest.mark.parametrize(("c", "s"), [(5, 2), (6, 3), (9, 8), (10, 5), (12, 10), (19, 17), (4, 4)])
def test_pick_channels_distinct_and_uniform(c: int, s: int) -> None:
    n = 30_000
    cols = pick_channels(n, c, s, np.random.default_rng(3))
    chosen = np.column_stack(cols)
    assert chosen.shape == (n, s)
    assert (np.sort(chosen, axis=1)[:, 1:] != np.sort(chosen, axis=1)[:, :-1]).all()
    counts = Counter(frozenset(row) for row in chosen.tolist())
    n_sets = math.comb(c, s)
    assert len(counts) == n_sets
    expected = n / n_sets
    chi2 = sum((v - expected) ** 2 / expected for v in counts.values())
    # chi-square with n_sets-1 dof: mean n_sets-1, sd sqrt(2(n_sets-1)); 6 sd margin.
    assert chi2 < (n_sets - 1) + 6 * math.sqrt(2 * max(1, n_sets - 1)) + 1


def test_pick_channels_samplers_identical() -> None:
    """The comparison and membership-mask duplicate checks give the same channels."""
    import sim.trace as ch

    for s in (2, 5, 17, 30):
        a = ch.pick_channels(500, 40, s, np.random.default_rng(s))
        old = ch._COMPARE_MAX_SELECT
        try:
            ch._COMPARE_MAX_SELECT = 0 if s <= old else 100
            b = ch.pick_channels(500, 40, s, np.random.default_rng(s))
        finally:
            ch._COMPARE_MAX_SELECT = old
        assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


def test_same_seed_same_trace() -> None:
    cfg = ChannelConfig(6, 2, 2, 0.1)
    a = generate_trace(cfg, 9, 500, np.random.default_rng(42)).ok
    b = generate_trace(cfg, 9, 500, np.random.default_rng(42)).ok
    c = generate_trace(cfg, 9, 500, np.random.default_rng(43)).ok
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_trace_shape_and_past_end() -> None:
    tr = generate_trace(ChannelConfig(3), 4, 10, np.random.default_rng(0), past_end="lost")
    assert tr.ok.shape == (10, 4)
    assert tr.n_agents == 4
    assert not tr.uplink(10).any()


def test_lone_agv_without_errors_always_received() -> None:
    ok = generate_trace(ChannelConfig(3, 2, 1), 1, 200, np.random.default_rng(0)).ok
    assert ok.all()


def test_periodic_transmits_exactly_every_d_slots() -> None:
    """With no contention and no loss, ok is exactly the transmit pattern."""
    d = 4
    ok = generate_trace(
        ChannelConfig(50, 1, d, access="periodic"), 1, 40, np.random.default_rng(1)
    ).ok
    slots = np.flatnonzero(ok[:, 0])
    assert np.all(np.diff(slots) == d)
    assert slots[0] < d


def test_full_load_single_channel_never_succeeds() -> None:
    ok = generate_trace(ChannelConfig(1, 1, 1), 3, 100, np.random.default_rng(0)).ok
    assert not ok.any()


def test_received_implies_channel_condition_small() -> None:
    """C=2, S=1, D=1, K=2: both transmit every slot; success iff they pick different channels,
    and then both succeed."""
    ok = generate_trace(ChannelConfig(2, 1, 1), 2, 2000, np.random.default_rng(5)).ok
    assert np.array_equal(ok[:, 0], ok[:, 1])
    assert 0.45 < ok[:, 0].mean() < 0.55


def test_chunking_does_not_change_the_distribution() -> None:
    """Long traces are generated in chunks; chunk boundaries must not bias the rate."""
    cfg = ChannelConfig(20, 2, 2)
    ok = generate_trace(cfg, 100, 30_000, np.random.default_rng(9)).ok  # spans several chunks
    rate = ok.mean(axis=1)
    half = len(rate) // 2
    se = rate.std() / math.sqrt(half)
    assert abs(rate[:half].mean() - rate[half:].mean()) < 5 * se * math.sqrt(2)


# ---------------------------------------------------------------- Monte Carlo vs closed form

GRID = [
    ChannelConfig(1, 1, 1),
    ChannelConfig(1, 1, 4),
    ChannelConfig(5, 2, 2),
    ChannelConfig(5, 2, 2, 0.3),
    ChannelConfig(10, 3, 3, 0.1),
    ChannelConfig(60, 2, 2, 0.1),
    ChannelConfig(8, 8, 2, 0.2),
    ChannelConfig(12, 10, 1, 0.05),
    ChannelConfig(40, 20, 2, 0.1),  # membership-mask sampler (S > 16)
    ChannelConfig(6, 2, 3, 0.2, "periodic"),
    ChannelConfig(1, 1, 5, 0.0, "periodic"),
]


@pytest.mark.parametrize("cfg", GRID, ids=lambda c: c.spec())
@pytest.mark.parametrize("k", [1, 4, 15])
def test_montecarlo_within_4_stderr(cfg: ChannelConfig, k: int) -> None:
    n = 20_000
    p_hat, se = montecarlo(cfg, k, n, np.random.default_rng(k * 1000 + cfg.channels))
    exact = p_success(cfg, k)
    # Degenerate cases (lone AGV without loss; p ~ 1e-10 never observed) give se ~ 0: allow
    # float rounding and, for an unobservable p, one success's worth of resolution.
    slack = 1e-12 + (1 / (n * k) if exact < 1 / (n * k) else 0.0)
    assert abs(p_hat - exact) <= 4 * se + slack, (p_hat, se, exact)


def test_montecarlo_stderr_shrinks_with_slots() -> None:
    cfg = ChannelConfig(10, 2, 2, 0.1)
    _, se_small = montecarlo(cfg, 20, 2_000, np.random.default_rng(0))
    _, se_big = montecarlo(cfg, 20, 32_000, np.random.default_rng(0))
    assert se_big < se_small / 2.5


@settings(max_examples=25, deadline=None)
@given(
    c=st.integers(1, 8),
    s_frac=st.floats(0, 1),
    d=st.integers(1, 5),
    sigma=st.sampled_from([0.0, 0.1, 0.5]),
    k=st.integers(1, 12),
    seed=st.integers(0, 2**31),
)
def test_montecarlo_agrees_randomised(
    c: int, s_frac: float, d: int, sigma: float, k: int, seed: int
) -> None:
    s = 1 + int(s_frac * (c - 1))
    cfg = ChannelConfig(c, s, d, sigma)
    p_hat, se = montecarlo(cfg, k, 4_000, np.random.default_rng(seed))
    exact = p_success(cfg, k)
    # 5 sd here: hypothesis runs many cases, and tiny p gives a noisy se estimate.
    assert abs(p_hat - exact) <= 5 * se + 1e-3


@settings(max_examples=30, deadline=None)
@given(
    c=st.integers(1, 10),
    s_frac=st.floats(0, 1),
    d=st.integers(1, 4),
    k=st.integers(1, 25),
    access=st.sampled_from(["bernoulli", "periodic"]),
    seed=st.integers(0, 2**31),
)
def test_trace_invariants(c: int, s_frac: float, d: int, k: int, access: str, seed: int) -> None:
    """Each received AGV owns a channel alone in that slot, so at most C receptions per slot;
    sigma = 1 erases everything."""
    s = 1 + int(s_frac * (c - 1))
    cfg = ChannelConfig(c, s, d, 0.0, access)  # type: ignore[arg-type]
    ok = generate_trace(cfg, k, 200, np.random.default_rng(seed)).ok
    assert (ok.sum(axis=1) <= c).all()
    lossy = ChannelConfig(c, s, d, 1.0, access)  # type: ignore[arg-type]
    assert not generate_trace(lossy, k, 50, np.random.default_rng(seed)).ok.any()


@pytest.mark.parametrize("access", ["bernoulli", "periodic"])
def test_shorter_trace_is_a_prefix(access: str) -> None:
    """Changing the length (an episode's slot cap) does not change the earlier slots."""
    cfg = ChannelConfig(8, 2, 3, 0.1, access)  # type: ignore[arg-type]
    long = generate_trace(cfg, 30, 9000, np.random.default_rng(11)).ok
    for n in (1, 57, 4096, 5000):
        short = generate_trace(cfg, 30, n, np.random.default_rng(11)).ok
        assert np.array_equal(short, long[:n])


def test_float_and_exact_closed_form_agree() -> None:
    """The float fast path equals exact rational arithmetic (random grid incl. edge cases)."""
    from sim.channel import _p_success_exact

    rng = np.random.default_rng(0)
    cases = [(2, 2, 1, 0.0, 1), (2, 2, 1, 0.0, 2), (1, 1, 1, 0.0, 1), (60, 12, 1, 1.0, 3)]
    for _ in range(400):
        c = int(rng.integers(1, 61))
        cases.append(
            (c, int(rng.integers(1, min(c, 12) + 1)), int(rng.integers(1, 31)),
             float(rng.choice([0.0, 0.05, 0.3, 0.9, 1.0])), int(rng.integers(1, 400)))
        )  # fmt: skip
    for c, s, d, sigma, k in cases:
        cfg = ChannelConfig(c, s, d, sigma)
        assert p_success(cfg, k) == pytest.approx(_p_success_exact(cfg, k), rel=1e-11, abs=1e-300)
