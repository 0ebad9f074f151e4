"""The paper's Section 4-5 claims as one data table: what it says, its number, and how our
reproduction computes and judges ours (:mod:`bench.report.claims`). Nothing here is
computed; changing a target changes the verdict, never the runs."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class PaperClaim:
    """One claim. ``numbers`` are the paper's figures and our judging tolerances."""

    figure: str
    claim: str
    paper: str
    how: str
    numbers: dict[str, float] = field(default_factory=dict)


PAPER: dict[str, PaperClaim] = {
    "fig4a": PaperClaim(
        "Fig. 4(a)",
        "with C = S = 1, a larger interval D raises throughput at high load",
        "throughput improves with larger D",
        "fig4 panel (a): at the largest swept K, the D with the highest closed-form "
        "throughput; 'yes' if it is the largest swept D and throughput rises with D there",
    ),
    "fig4c": PaperClaim(
        "Fig. 4(c)",
        "for C = 60, D = 2, single-link throughput overtakes multi-link at K = 72",
        "K = 72",
        "closed form (DESIGN section 8): smallest K after which throughput(S=1) > "
        "throughput(S) for all larger K; 'yes' if S = 2 crosses within ±2 of 72",
        {"C": 60, "D": 2, "K": 72, "tolerance_K": 2},
    ),
    "fig5": PaperClaim(
        "Fig. 5",
        "comm (ideal) beats local reasoning by 54.42% beyond K = 30",
        "54.42%",
        "gain = (W_local - W_comm) / W_local, mean over the "
        "swept K with 30 < K <= 60; 'yes' if within 10 percentage points",
        {"gain_pct": 54.42, "K_above": 30, "K_max": 60, "tolerance_pp": 10.0},
    ),
    "fig6": PaperClaim(
        "Fig. 6",
        "comm over a C = S = 1 channel beats local by 17.27% near D = 25, "
        "with an interior optimum D*",
        "17.27% at D ≈ 25",
        "gain = (W_local - W_comm(D)) / W_local at the swept D nearest 25; D* = argmin_D "
        "W_comm(D); 'yes' if the gain is within 10 pp",
        {"gain_pct": 17.27, "D": 25, "tolerance_pp": 10.0},
    ),
    "fig7": PaperClaim(
        "Fig. 7",
        "at K = 60 (C = 60, D = 2) the best number of selected channels is "
        "S = 10; beyond it more copies add contention",
        "S* = 10 at K = 60",
        "S* = argmin_S W(S, K=60) over the swept S (our reading of the paper's "
        "garbled 'inflection point at K = 10 when the number of AGVs is 60'); 'yes' if "
        "S* = 10, 'direction only' if S* is interior (an optimum exists but elsewhere)",
        {"S": 10, "K": 60},
    ),
    "fig8": PaperClaim(
        "Fig. 8",
        "more channels C lower the makespan, but the benefit saturates",
        "saturation in C",
        "per K >= 20: total = W(C_min) - min_C W, tail = improvement added by the last "
        "three C values; 'yes' if total > 2% of W(C_min) and tail < 10% of total "
        "(median over K), 'direction only' if C helps without saturating",
        {"K_min": 20, "total_min": 0.02, "tail_max": 0.10, "tail_values": 3},
    ),
    "trend": PaperClaim(
        "{figure} (trend)",
        "for every {what}, the makespan first falls with K "
        "(parallel production), then rises (congestion)",
        "a turning point in K",
        "K* = argmin_K mean makespan per curve; 'yes' if K* is interior "
        "(neither the smallest nor the largest swept K) for every curve, 'direction only' "
        "if for some",
    ),
}
