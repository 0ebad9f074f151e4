"""The run kinds' names, known without importing them: an experiment file is checked against
this list (:mod:`bench.experiments.files`), and the report reads a store without loading the
solvers and the simulator. :data:`bench.experiments.runs.RUN_KINDS` has their functions, in
this order (checked when it is imported)."""

from __future__ import annotations

KIND_NAMES = (
    "probe",
    "greedy",
    "solve",
    "evaluate",
    "gap",
    "episode",
    "channel",
    "reference",
    "replay",
    "bound_probe",
)
