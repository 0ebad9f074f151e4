"""Convergence curve of an annealing run as a PNG."""

from __future__ import annotations

from pathlib import Path

from instances.errors import InputError
from instances.result import Result
from instances.writers import atomic_path


def plot_convergence(result: Result, path: str | Path) -> Path:
    """Write the current and best objective per iteration of ``result`` to ``path`` (PNG).

    ``result.stats.search`` must hold the histories (as :func:`solve_sa` returns); the greedy
    start is drawn as a dashed line.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    search = result.stats.search
    if search is None:
        raise InputError(
            "result has no convergence history (not an SA result?)", field="stats.history_current"
        )
    out = Path(path)
    fig, ax = plt.subplots(figsize=(7, 4), dpi=110)
    try:
        cur, best = search.history_current, search.history_best
        its = range(1, len(cur) + 1)
        ax.plot(its, cur, lw=0.8, color="tab:blue", alpha=0.7, label="current W")
        ax.plot(its, best, lw=1.6, color="tab:red", label="best W")
        ax.axhline(search.greedy_makespan, ls="--", lw=1, color="grey", label="greedy start")
        ax.set_xlabel("iteration")
        ax.set_ylabel("objective W (estimated makespan + penalty)")
        ax.set_title(
            f"{result.method}: makespan {result.makespan}, "
            f"{result.stats.iterations or len(cur)} iterations, "
            f"{result.runtime_s:.2f} s"
        )
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right")
        fig.tight_layout()

        with atomic_path(out) as tmp:
            fig.savefig(tmp, format="png")
    finally:
        plt.close(fig)
    return out
