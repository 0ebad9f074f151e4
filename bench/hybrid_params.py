"""The cpsat and milp methods' parameters, in a module of their own: checking them imports
neither OR-Tools, HiGHS, Pyomo nor the SA kernels (:mod:`bench.hybrid` does), so a command's
wall cap is held from before those imports (issue 24)."""

from __future__ import annotations

from pydantic import Field

from models.params import ExactParams


class HybridParams(ExactParams):
    """:class:`ExactParams` plus the choice of the SA/LNS start (the cpsat and milp methods'
    parameters in :mod:`bench.registry`)."""

    sa_start: bool = Field(
        True,
        strict=True,
        description="Without a warm start: start from an SA/LNS plan (its default "
        "deterministic budget, under the same wall-clock cap).",
    )

    def exact(self) -> ExactParams:
        """The exact model's own parameters."""
        return ExactParams(**{k: getattr(self, k) for k in ExactParams.model_fields})
