"""The paper's Section 4-5 claims as one data table: what it says, its number, and how our
reproduction computes and judges ours (:mod:`bench.report.claims`). Nothing here is
computed; changing a target changes the verdict, never the runs.

Verdicts (:mod:`bench.report.paired`): ``reproduced``; ``refuted`` (the paper's number lies
outside our paired CI, or the paired difference has the other sign; the evidence is in
'ours'); ``unresolved`` (the paired CI contains 0, or the data cannot tell); ``not run``."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class PaperClaim:
    """One claim. ``numbers`` are the paper's figures and the points that judge them."""

    figure: str
    claim: str
    paper: str
    how: str
    sweep: str | None  # the sweep whose runs judge it (None: closed form only)
    numbers: dict[str, float] = field(default_factory=dict)


_PAIRED = "paired t 95% CI over the seeds with the sign test beside it"
PAPER: dict[str, PaperClaim] = {
    "fig4a": PaperClaim(
        "Fig. 4(a)",
        "with C = S = 1, a larger interval D raises throughput at high load",
        "throughput improves with larger D",
        "fig4 panel (a): at the largest swept K, closed-form throughput per D; reproduced if "
        "it rises with D there (exact: no sampling)",
        "fig4",
    ),
    "fig4c": PaperClaim(
        "Fig. 4(c)",
        "for C = 60, D = 2, single-link throughput overtakes multi-link at K = 72",
        "K = 72",
        "closed form (DESIGN section 8): smallest K after which throughput(S=1) > "
        "throughput(S) for all larger K; reproduced only if S = 2 crosses at 72 (exact: no "
        "sampling, no tolerance); the readings that would give 72 are tabulated below",
        None,
        {"C": 60, "D": 2, "K": 72},
    ),
    "fig5": PaperClaim(
        "Fig. 5",
        "comm (ideal) beats local reasoning by 54.42% beyond K = 30",
        "54.42%",
        "per seed: gain = (W_local - W_comm) / W_local averaged over the verdict K with "
        f"30 < K <= 60; {_PAIRED}; reproduced if 54.42% lies inside the CI, else refuted "
        "(distance given); W_local / W_comm - 1 beside it",
        "fig5",
        {"gain_pct": 54.42, "K_above": 30, "K_max": 60},
    ),
    "fig5_beyond10": PaperClaim(
        "Fig. 5 (beyond 10)",
        "uncontrolled and local degrade beyond 10 AGVs",
        "makespan grows for K > 10",
        "per scheme and seed: the least-squares slope of W over the verdict K in [10, 60]; "
        f"{_PAIRED}; reproduced if the slope is significantly > 0 for both schemes, refuted "
        "if it is significantly < 0 for either, else unresolved",
        "fig5",
        {"K": 10},
    ),
    "fig5_sigma": PaperClaim(
        "Fig. 5 (sigma)",
        "with sigma = 0.1 and 0.3 the degradation from ideal comm is notably smaller than "
        "the non-communication baselines'",
        "smaller than the baselines' loss",
        "per seed: loss = mean over the verdict K >= 10 of (W_scheme - W_ideal) / W_ideal; "
        f"the difference local's loss - the sigma curve's loss (S = 1), {_PAIRED}; "
        "reproduced if > 0 for both sigma (local loses less than uncontrolled)",
        "fig5",
        {"K_min": 10},
    ),
    "fig5_duplication": PaperClaim(
        "Fig. 5 (S = 2)",
        "the robustness to sigma is due to multi-link duplication",
        "duplication mitigates single-link error",
        "per sigma and seed: mean over the verdict K >= 10 of (W_S1 - W_S2) / W_S1; "
        f"{_PAIRED}; reproduced if > 0 for both sigma, refuted if < 0 for either",
        "fig5",
        {"K_min": 10},
    ),
    "fig6": PaperClaim(
        "Fig. 6",
        "comm over a C = S = 1 channel beats local by 17.27% near D = 25",
        "17.27% at D ≈ 25",
        "per seed: gain = (W_local - W(D)) / W_local at the verdict D nearest 25; "
        f"{_PAIRED}; reproduced if 17.27% lies inside the CI; the row lists every swept "
        "curve (contention, tdma: contention-free every D slots, fallback=local) and D "
        "whose CI contains 17.27%",
        "fig6",
        {"gain_pct": 17.27, "D": 25},
    ),
    "fig6_dstar": PaperClaim(
        "Fig. 6 (D*)",
        "the makespan has an interior optimum D* (contention at small D, staleness at large D)",
        "an interior D*",
        "D* = argmin of the mean over the verdict D; per seed W(D_min) - W(D*) and "
        f"W(D_max) - W(D*), {_PAIRED}; reproduced if both > 0; D* at an end: refuted if it "
        "beats its neighbour, else unresolved",
        "fig6",
    ),
    "kf3_d": PaperClaim(
        "Key finding 3 (D)",
        "the interval D* best for scheduling differs from the one that maximises throughput "
        "(Figs. 4, 6)",
        "D*(makespan) != D*(throughput)",
        "D_thr = argmax over the verdict D of the closed-form throughput (C = S = 1, K = 60); "
        f"D* as in Fig. 6 (D*); per seed W(D_thr) - W(D*), {_PAIRED}; reproduced if > 0; "
        "if they coincide, refuted when the runner-up is worse (paired), else unresolved",
        "fig6",
        {"K": 60},
    ),
    "reservation": PaperClaim(
        "Key finding 2 (reservation)",
        "at a high AGV-to-channel ratio reservation-based access beats contention",
        "reservation better at high K/C",
        "Fig. 6's setting (K/C = 60): per seed the mean over the verdict D of "
        f"(W_contention - W_tdma) / W_contention (tdma: a reserved slot every D), {_PAIRED}; "
        "reproduced if > 0, refuted if < 0",
        "fig6",
    ),
    "fig7_k60": PaperClaim(
        "Fig. 7 (reading K = 60)",
        "at K = 60 (C = 60, D = 2) the best number of selected channels is S = 10; beyond "
        "it more copies add contention",
        "S* = 10 at K = 60",
        "S* = argmin of the mean over S at K = 60; if S* = 10, per seed W(neighbour S) - "
        f"W(10) for both neighbours, {_PAIRED}, reproduced if both > 0; otherwise W(10) - "
        "W(S*), refuted if > 0, else unresolved",
        "fig7",
        {"S": 10, "K": 60},
    ),
    "fig7_k10": PaperClaim(
        "Fig. 7 (reading K = 10)",
        "the inflection appears at K = 10: multi-link helps up to K = 10, beyond it more "
        "copies add contention",
        "S* > 1 at K = 10, smaller S* above",
        "S* at K = 10 and at the largest K (means); if S*(10) > 1, per seed W(1) - W(S*), "
        f"{_PAIRED}: reproduced if > 0 and S*(K_max) < S*(10); if S*(10) = 1, refuted when "
        "the runner-up is worse (paired); else unresolved",
        "fig7",
        {"K": 10},
    ),
    "kf3_s": PaperClaim(
        "Key finding 3 (S)",
        "the number of selected channels best for scheduling differs from the one that "
        "maximises throughput (Figs. 4, 7)",
        "S*(makespan) != S*(throughput)",
        "at each verdict K >= 10: S_thr = argmax over S of the closed-form throughput (C = 60, "
        f"D = 2), S* = argmin of the mean W; per seed W(S_thr) - W(S*), {_PAIRED}; "
        "reproduced if > 0 at some K; coinciding optima refuted as in Key finding 3 (D)",
        "fig7",
    ),
    "s_influence": PaperClaim(
        "Fig. 7 (S's influence)",
        "as K grows, the number of selected channels S matters more",
        "influence of S grows with K",
        "per seed: the spread of W over S (std / mean across S) at the largest verdict K "
        f"minus at K = 10, {_PAIRED}; reproduced if > 0, refuted if < 0",
        "fig7",
    ),
    "fig8": PaperClaim(
        "Fig. 8",
        "more channels C lower the makespan, but the benefit saturates",
        "saturation in C",
        "within the paper's range (nine C up to 60; C = 120, 240, 10000 are beyond it) per "
        "seed, averaged over the verdict K >= 20: gain C_min -> C_max, and lower-half minus "
        "upper-half gain (C_min -> C_mid -> C_max, halves in log C), each relative to "
        f"W(C_min); {_PAIRED}; reproduced if both > 0 (helps, and saturates), refuted if "
        "either < 0",
        "fig8",
        {"K_min": 20, "C_max": 60},
    ),
    "trend": PaperClaim(
        "{figure} (trend)",
        "for every {what}, the makespan first falls with K (parallel production), then rises "
        "(congestion)",
        "a turning point in K",
        "per curve K* = argmin of the mean over the verdict K; per seed W(K_min) - W(K*) and "
        f"W(K_max) - W(K*), {_PAIRED}; a curve holds if both > 0; reproduced if every curve "
        "holds, refuted if any curve's K* is an end that beats its neighbour (paired)",
        None,
    ),
}
