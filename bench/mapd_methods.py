"""The built-in MAPD methods (``agvbench mapd --method``), registered in
:data:`bench.registry.MAPD_METHODS`: each a factory ``make(problem, starts, seed) ->
MapdController`` (:mod:`sim.mapd`); a plugin's factory has the same shape."""

from __future__ import annotations

from heuristics.mapd import TokenPassing
from heuristics.mapd_pibt import PACKAGE, PymapfPibt
from instances.errors import InputError
from instances.streams import Domain, stream
from sim.mapd import MapdController, MapdProblem


def greedy(problem: MapdProblem, starts: list[int], seed: int) -> MapdController:
    """Token passing taking the nearest free task first (``heuristics.mapd``)."""
    return TokenPassing(problem, starts, "greedy")


def tp(problem: MapdProblem, starts: list[int], seed: int) -> MapdController:
    """Token passing (``heuristics.mapd``)."""
    return TokenPassing(problem, starts, "tp")


def pibt(problem: MapdProblem, starts: list[int], seed: int) -> MapdController:
    """The optional peer package's PIBT, with its own named stream."""
    try:
        return PymapfPibt(problem, len(starts), stream(seed, Domain.MAPD_PEER))
    except ImportError:
        msg = f"needs the optional peer package: pip install {PACKAGE}"
        raise InputError(msg, field="--method") from None
