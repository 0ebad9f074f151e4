"""What the paper's figure sweeps (Figs. 4-8, the experiment files ``named/fig*.toml``) share
with the code: the task assignment inside their episodes and the labels the report reads."""

from __future__ import annotations

from typing import Any

from bench.registry import online_method

# Task assignment inside the episodes: ``sa`` (the default, the paper's own method) runs
# SA/LNS at every batch release, from the previous release's plan with a cooling schedule of
# max(0.25, new / open) of the 919 levels (heuristics.assigners.SAAssigner; 0.04-0.06 s per
# release on the paper preset at K = 60). Its own stop ends it; the wall-clock limit is set
# far above that so it never binds -- a binding wall-clock stop would make a run depend on
# the machine's load. Quick versions cap it at 100 iterations per release. ``greedy`` is the
# deterministic, cheaper alternative (--mrta greedy). The experiment files write the same.
DEFAULT_MRTA = "sa"
# SimConfig fields of the task assignment (its old flat names too: bench.experiments.canonical)
ASSIGNMENT_FIELDS = ("mrta", "params", "mrta_time_limit", "mrta_iterations")


def episode_mrta(choice: str, quick: bool) -> dict[str, Any]:
    """SimConfig fields for the figure sweeps' task assignment (see the comment above); any
    method with an online assigner (a plugin too) is passed on by name."""
    online_method(choice, "--mrta")  # an unknown name or an offline-only method fails here
    if choice != "sa":
        return {"mrta": choice}
    if quick:
        return {"mrta": "sa", "params": {"time_limit": 60.0, "iterations": 100}}
    return {"mrta": "sa", "params": {"time_limit": 60.0}}


# Fig. 5's schemes, in the report's column order (fig5.toml defines each).
SCHEMES: tuple[str, ...] = (
    "uncontrolled",
    "local",
    "comm ideal",
    "comm sigma=0.1",
    "comm sigma=0.3",
    "comm sigma=0.1 S=2",
    "comm sigma=0.3 S=2",
)
# A block whose point has EXTRA is a variant beside the figure's grid (another reading of
# the paper); the report shows it as its own table or reference line.
EXTRA = "extra"
# The verdict rows (bench/report/claims*.py) are paired tests over VERDICT_SEEDS at the
# points below (the files' blocks `like` a grid, `at` these values); the rest of each figure's
# grid keeps 5 seeds (it draws the figure only). A claim uses the points with the most seeds,
# so the quick versions (3 seeds everywhere) are judged the same way.
VERDICT_SEEDS = tuple(range(20))
VERDICT_K5 = (2, 10, 20, 40, 60)  # Fig. 5, every scheme
VERDICT_D6 = (2, 5, 25, 60, 150)  # Fig. 6, contention, tdma and fallback=local
VERDICT_K7 = (2, 10, 20, 60)  # Fig. 7, every S
VERDICT_C8, VERDICT_K8 = (1, 8, 60), (20, 40, 60)  # Fig. 8 within the paper's C <= 60
# The paper's literal A* (docs/simulator.md): Manhattan h, penalty at M >= kappa_star.
LITERAL_ASTAR: dict[str, Any] = {"astar_heuristic": "manhattan", "count_self": False}
LITERAL = "literal A*"
# The paper's fallback (sim.channel_config, fallback=local): a stale map makes an AGV reason
# as the local scheme.
FALLBACK = "fallback=local"
# Fig. 8's no-contention row (fig8.toml): C at the documented maximum, so that with K <= 60
# AGVs sending every other slot a copy collides with probability below 0.3%.
NO_CONTENTION_C = 10_000
