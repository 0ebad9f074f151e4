"""The paper's Section 4-5 claims as one data table: what it says, its number, and how our
reproduction computes and judges ours (:mod:`bench.report.claims`). Nothing here is
computed; changing a target changes the verdict, never the runs.

Verdicts: ``reproduced``; ``refuted`` (ours is outside the tolerance, or the paper's
reading is beaten by another with non-overlapping 95% CIs; the evidence is in 'ours');
``unresolved`` (the CIs overlap, or the data cannot tell); ``not run``."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class PaperClaim:
    """One claim. ``numbers`` are the paper's figures and our judging tolerances."""

    figure: str
    claim: str
    paper: str
    how: str
    sweep: str | None  # the sweep whose runs judge it (None: closed form only)
    numbers: dict[str, float] = field(default_factory=dict)


PAPER: dict[str, PaperClaim] = {
    "fig4a": PaperClaim(
        "Fig. 4(a)",
        "with C = S = 1, a larger interval D raises throughput at high load",
        "throughput improves with larger D",
        "fig4 panel (a): at the largest swept K, closed-form throughput per D; reproduced if "
        "it rises with D there",
        "fig4",
    ),
    "fig4c": PaperClaim(
        "Fig. 4(c)",
        "for C = 60, D = 2, single-link throughput overtakes multi-link at K = 72",
        "K = 72",
        "closed form (DESIGN section 8): smallest K after which throughput(S=1) > "
        "throughput(S) for all larger K; reproduced if S = 2 crosses within ±2 of 72; the "
        "readings that would give 72 are tabulated below",
        None,
        {"C": 60, "D": 2, "K": 72, "tolerance_K": 2},
    ),
    "fig5": PaperClaim(
        "Fig. 5",
        "comm (ideal) beats local reasoning by 54.42% beyond K = 30",
        "54.42%",
        "gain = (W_local - W_comm) / W_local (the reading that matches 'efficiency gain'), "
        "mean over the swept K with 30 < K <= 60; also W_local / W_comm - 1; reproduced if "
        "the first is within 10 percentage points",
        "fig5",
        {"gain_pct": 54.42, "K_above": 30, "K_max": 60, "tolerance_pp": 10.0},
    ),
    "fig5_beyond10": PaperClaim(
        "Fig. 5 (beyond 10)",
        "uncontrolled and local degrade beyond 10 AGVs",
        "makespan grows for K > 10",
        "per scheme: W(K=10) against the least W over K > 10 (mean ± 95% CI); reproduced if "
        "for both W(10) is the least, refuted if for both some K > 10 is lower with "
        "non-overlapping CIs",
        "fig5",
        {"K": 10},
    ),
    "fig5_sigma": PaperClaim(
        "Fig. 5 (sigma)",
        "with sigma = 0.1 and 0.3 the degradation from ideal comm is notably smaller than "
        "the non-communication baselines'",
        "smaller than the baselines' loss",
        "loss = mean over K >= 10 of (W_scheme - W_ideal) / W_ideal; reproduced if every "
        "sigma curve (S = 1) loses less than half of what local loses",
        "fig5",
        {"K_min": 10},
    ),
    "fig5_duplication": PaperClaim(
        "Fig. 5 (S = 2)",
        "the robustness to sigma is due to multi-link duplication",
        "duplication mitigates single-link error",
        "per sigma: the share of swept K >= 10 where S = 2 has the lower mean makespan than "
        "S = 1; reproduced if >= 75% for both sigma, refuted if <= 25%, else unresolved",
        "fig5",
        {"K_min": 10},
    ),
    "fig6": PaperClaim(
        "Fig. 6",
        "comm over a C = S = 1 channel beats local by 17.27% near D = 25, with an interior "
        "optimum D*",
        "17.27% at D ≈ 25",
        "gain = (W_local - W(D)) / W_local at the swept D nearest 25, for the contention "
        "channel and the two bands (tdma: contention-free every D slots; silent: no uplink); "
        "reproduced if the contention gain is within 10 pp; the update period that gives "
        "17% is the largest tdma D with a gain >= 17.27%",
        "fig6",
        {"gain_pct": 17.27, "D": 25, "tolerance_pp": 10.0},
    ),
    "fig7_k60": PaperClaim(
        "Fig. 7 (reading K = 60)",
        "at K = 60 (C = 60, D = 2) the best number of selected channels is S = 10; beyond "
        "it more copies add contention",
        "S* = 10 at K = 60",
        "S* = argmin_S W(S, K=60) (mean ± 95% CI); reproduced if S* = 10, refuted if W(S*) "
        "and W(10) have non-overlapping CIs, else unresolved",
        "fig7",
        {"S": 10, "K": 60},
    ),
    "fig7_k10": PaperClaim(
        "Fig. 7 (reading K = 10)",
        "the inflection appears at K = 10: multi-link helps up to K = 10, beyond it more "
        "copies add contention",
        "S* > 1 at K = 10, smaller S* above",
        "S* at K = 10 and at the largest K (mean ± 95% CI); reproduced if S*(10) > 1 beats "
        "S = 1 with non-overlapping CIs and S*(K_max) < S*(10), refuted if S = 1 is best at "
        "K = 10 with non-overlapping CIs, else unresolved",
        "fig7",
        {"K": 10},
    ),
    "fig8": PaperClaim(
        "Fig. 8",
        "more channels C lower the makespan, but the benefit saturates",
        "saturation in C",
        "per K >= 20, against the no-contention row (C = 10000): C helps if W(C_min) is "
        "above it with non-overlapping 95% CIs; C_sat = the smallest C from which no finite C "
        "is distinguishable from it; reproduced if C_sat is below the largest finite C at "
        "every K where C helps, refuted if it is at none, unresolved otherwise",
        "fig8",
        {"K_min": 20},
    ),
    "trend": PaperClaim(
        "{figure} (trend)",
        "for every {what}, the makespan first falls with K (parallel production), then rises "
        "(congestion)",
        "a turning point in K",
        "K* = argmin_K mean makespan per curve; reproduced if K* is interior (neither the "
        "smallest nor the largest swept K) for every curve, refuted if for none",
        None,
    ),
}
