"""Registries and plugins: examples/my_assigner.py, copied to a fresh directory, works through
``solve --method``, ``simulate --mrta`` and the gap sweep; unknown names fail in one line."""

from __future__ import annotations

from pathlib import Path

import pytest

from bench.experiments.runs import gap_run
from bench.experiments.sweeps import expand, get_sweep
from bench.methods import Method
from bench.registry import METHODS, method, online_method
from instances.errors import InputError
from tests.bench.conftest import Runner, assert_one_line_error, example_dir

PLUGIN = "my_assigner:NearestFirst"


@pytest.fixture
def plugin_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A directory holding only a copy of the example, made the current directory."""
    return example_dir("my_assigner.py", tmp_path, monkeypatch)


def test_builtins_are_registered_with_their_roles() -> None:
    assert [e.name for e in METHODS][:4] == ["greedy", "sa", "cpsat", "milp"]
    assert all(e.description for e in METHODS)
    assert method("sa").assigner is not None and method("sa").title == "SA/LNS"
    assert method("cpsat").assigner is None and method("cpsat").exact
    with pytest.raises(InputError, match="no online task assigner"):
        online_method("milp")
    with pytest.raises(InputError, match="unknown method 'bogus'"):
        method("bogus")


def test_methods_command_lists_each_kind(cli: Runner) -> None:
    rows = cli("methods", "--json").json()
    kinds = {(r["kind"], r["name"]) for r in rows}
    assert {("method", "sa"), ("scheme", "comm"), ("channel", "contention")} <= kinds
    assert all(r["description"] for r in rows)


def test_plugin_solves_offline(cli: Runner, plugin_dir: Path, small_file: Path) -> None:
    r = cli("solve", small_file, "--method", PLUGIN, "--json")
    assert r.code == 0, r.err
    d = r.json()
    assert d["method"] == PLUGIN and d["status"] == "feasible" and d["feasible"]
    assert_one_line_error(
        cli("solve", small_file, "--method", PLUGIN, "--param", "alpha=0.9"), "--param alpha"
    )


def test_plugin_assigns_online(cli: Runner, plugin_dir: Path, small_file: Path) -> None:
    r = cli("simulate", small_file, "--mrta", PLUGIN, "--scheme", "local", "--json")
    assert r.code == 0, r.err
    m = r.json()
    assert m["tasks_done"] == m["n_tasks"] and not m["failed"]
    greedy = cli("simulate", small_file, "--mrta", "greedy", "--scheme", "local", "--json")
    assert greedy.json()["makespan"] != m["makespan"]  # the plugin's plan, not greedy's


def test_plugin_gets_a_gap_column(plugin_dir: Path) -> None:
    sweep = get_sweep("gap", quick=True, methods=("greedy", PLUGIN))
    assert sweep.variant == f"quick+methods=greedy,{PLUGIN}"
    assert f"{PLUGIN}_gap" in sweep.metrics and "sa_gap" not in sweep.metrics
    spec = next(s for s in expand(sweep) if s.config["stage"] == "heuristic")
    out = gap_run({**spec.config, "schemes": [], "replay_exact": False}, spec.seed)
    assert out[f"{PLUGIN}_valid"] is True and out[f"{PLUGIN}_makespan"] >= out["opt_makespan"]
    assert (
        out[f"{PLUGIN}_gap"]
        == (out[f"{PLUGIN}_makespan"] - out["opt_makespan"]) / out["opt_makespan"]
    )


@pytest.mark.slow
def test_plugin_through_the_gap_sweep_cli(cli: Runner, plugin_dir: Path) -> None:
    methods = f"greedy,{PLUGIN}"
    r = cli("sweep", "gap", "--quick", "--methods", methods, "--db", "g.sqlite", "--out", "rep")
    assert r.code == 0, r.err
    md = (plugin_dir / "rep" / "gap.md").read_text()
    assert "NearestFirst gap" in md and "greedy gap" in md and "SA/LNS gap" not in md


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        (["sweep", "smoke", "--quick", "--mrta", "bogus"], ["--mrta", "bogus"]),
        (["sweep", "smoke", "--quick", "--mrta", "cpsat"], ["--mrta", "online"]),
        (["sweep", "fig5", "--methods", "greedy"], ["--methods", "gap"]),
        (["sweep", "gap", "--methods", "greedy,nope"], ["--methods", "nope"]),
        (["sweep", "gap", "--methods", "nomodule_xyz:Thing"], ["--methods", "nomodule_xyz"]),
    ],
)
def test_unknown_names_are_one_line(cli: Runner, argv: list[str], needles: list[str]) -> None:
    assert_one_line_error(cli(*argv, "--db", "/nonexistent/x.sqlite"), *needles)


def test_unknown_names_in_solve_and_simulate(cli: Runner, small_file: Path) -> None:
    assert_one_line_error(cli("solve", small_file, "--method", "bogus"), "--method", "bogus")
    bad = cli("simulate", small_file, "--mrta", "cpsat")
    assert_one_line_error(bad, "--mrta", "online")
    assert_one_line_error(cli("simulate", small_file, "--scheme", "chaos"), "--scheme", "chaos")


def test_a_method_object_plugin_keeps_its_parts() -> None:
    m = METHODS._adapt(Method("x", "d", label="X"), "pkg.mod:x")
    assert m.name == "pkg.mod:x" and m.title == "X" and m.solve is None


def test_a_builtin_is_one_module_plus_its_registration_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, cli: Runner, small_file: Path
) -> None:
    """The docs/architecture.md recipe: a solver function whose ``params`` annotation is its
    pydantic model, registered by one ``METHODS.add`` line."""
    (tmp_path / "nearest_mod.py").write_text(
        "from pydantic import BaseModel\n"
        "from instances.greedy import solve_greedy\n\n"
        "class NearestParams(BaseModel):\n"
        "    iterations: int = 1\n\n"
        "def solve(inst, params: NearestParams, rng):\n"
        "    assert isinstance(params, NearestParams)\n"
        "    return solve_greedy(inst)\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(METHODS, "_entries", dict(METHODS._entries))
    monkeypatch.setattr(METHODS, "_loaded", {})
    METHODS.add("nearest", "nearest pickup first", "nearest_mod:solve")
    ok = cli("solve", small_file, "--method", "nearest", "--param", "iterations=3", "--json")
    assert ok.code == 0 and ok.json()["status"] == "feasible", ok.err
    assert_one_line_error(
        cli("solve", small_file, "--method", "nearest", "--param", "t0=1"), "--param t0"
    )
    assert "nearest" in {r["name"] for r in cli("methods", "--json").json()}
