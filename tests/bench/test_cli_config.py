"""One configuration form: every field of ``simulate``'s and ``solve``'s models is a flag
(generated, none written by hand) and a key of ``--config FILE``; methods own their
parameters (``--param``), for built-ins and plugins alike; old spellings still work one
release with one deprecation line."""

from __future__ import annotations

import inspect
import typing
from pathlib import Path
from typing import Any, Literal

import pytest
from pydantic import BaseModel

from bench.cli import model_options as mo
from bench.config_file import validate
from instances.greedy import solve_greedy
from tests.bench.conftest import EXAMPLES, Runner, assert_one_line_error

# the options of each command that are not a field of its models: files it reads or
# writes, output switches, the episode's wall cap, the config file itself (and --trace,
# an old spelling of the channel field)
IO_OPTIONS = {
    "simulate": {
        "plan",
        "json_out",
        "events",
        "animate",
        "animate_every",
        "time_limit",
        "allow_failed",
        "trace",
        "config",
        "help",
    },
    "solve": {"as_json", "output", "config", "help"},
    "generate": {"output", "name", "config", "help"},
    "sweep": {"name", "list_", "config", "as_json", "options", "help"},  # --config: experiment
}


def model_paths(model: type[BaseModel], prefix: str = "") -> set[str]:
    """Every field of ``model`` by its dotted path (a nested model's fields too)."""
    out: set[str] = set()
    for name, info in model.model_fields.items():
        sub = mo._model(mo._bare(info.annotation))
        out |= model_paths(sub, f"{prefix}{name}.") if sub is not None else {prefix + name}
    return out


def sections(command: str) -> tuple[mo.Section, ...]:
    from bench.cli import simulate, solve
    from bench.cli.sweep import SweepOptions
    from instances.generate import GeneratorConfig

    if command == "generate":
        return (mo.Section(GeneratorConfig),)
    if command == "sweep":
        return (mo.Section(SweepOptions),)
    return simulate.SECTIONS if command == "simulate" else (mo.Section(solve.SolveConfig),)


def other_value(leaf: mo.Leaf) -> tuple[Any, Any]:
    """A valid value of the field other than its default: (as given, as read back)."""
    special: dict[str, tuple[Any, Any]] = {
        "planner.scheme": ("local", "local"),
        "assignment.mrta": ("greedy", "greedy"),
        "assignment.params": ({"iterations": 7}, {"iterations": 7}),
        "channel": ("C=4,S=2", 4),
        "channel.model": ("tdma", "tdma"),
        "channel.params": ({"path": "t.npz"}, {"path": "t.npz"}),
        "method": ("sa", "sa"),
        "params": ({"iterations": 7}, {"iterations": 7}),
    }
    if leaf.path in special:
        return special[leaf.path]
    kind, default = leaf.kind, leaf.info.get_default(call_default_factory=True)
    if kind is bool:
        return not default, not default
    if typing.get_origin(kind) is Literal:
        value = next(v for v in typing.get_args(kind) if v != default)
        return value, value
    r = mo._range(leaf)
    assert r is not None, leaf.path
    value = kind(r.lo) + 1 if kind is int else (r.lo + min(r.hi, 1.0)) / 2
    value = value + 1 if value == default else value
    return value, value


def read_back(cfg: Any, path: str) -> Any:
    node = cfg
    for part in path.split("."):
        node = getattr(node, part)
    return node.channels if isinstance(node, BaseModel) else node


def base_for(path: str) -> dict[str, Any]:
    """What a field needs beside it to be valid (a channel's S <= C, a file's path)."""
    return {
        "channel.select": {"channel": {"channels": 4}},
        "channel.params": {"channel": {"model": "file"}},
        "uplink.select": {"uplink": {"sigma": 0.1}},
    }.get(path, {})


def as_argv(leaf: mo.Leaf, value: Any) -> list[str]:
    flag = leaf.flags[0]
    if leaf.kind is bool:
        return [flag if value else mo._switch(flag).split("/")[1]]
    if isinstance(value, dict):
        return [a for k, v in value.items() for a in (flag, f"{k}={v}")]
    return [flag, str(value)]


def toml_of(tree: dict[str, Any], prefix: str = "") -> str:
    """A small TOML writer for the nested trees of these tests."""
    lines = [f"{k} = {_toml(v)}" for k, v in tree.items() if not isinstance(v, dict)]
    for k, v in tree.items():
        if isinstance(v, dict):
            lines += [f"[{prefix}{k}]", toml_of(v, f"{prefix}{k}.")]
    return "\n".join(lines) + "\n"


def _toml(v: Any) -> str:
    return str(v).lower() if isinstance(v, bool) else repr(v) if isinstance(v, str) else str(v)


def nest(path: str, value: Any) -> dict[str, Any]:
    from bench.config_file import merge
    from bench.config_file import nest as nest_flat

    return merge(base_for(path), nest_flat({path: value}))


class Captured(Exception):
    pass


@pytest.fixture
def captured(monkeypatch: pytest.MonkeyPatch) -> list[dict[str, Any]]:
    """The merged config tree each command got (the episode or solve itself not run)."""
    from bench.cli import simulate, solve

    trees: list[dict[str, Any]] = []

    def fake_run(*args: Any) -> dict[str, Any]:
        trees.append(args[-1])
        return {"failed": False}

    def fake_solve(inst: Any, cfg: Any) -> Any:
        trees.append(cfg.model_dump())
        return solve_greedy(inst)

    monkeypatch.setattr(simulate, "_run", fake_run)
    monkeypatch.setattr(solve, "run_method", fake_solve)
    return trees


def built(command: str, tree: dict[str, Any]) -> Any:
    from bench.cli.simulate import Episode
    from bench.cli.solve import SolveConfig
    from sim.config import SimConfig

    if command == "solve":
        return SolveConfig(**tree)
    tree = dict(tree)
    return validate(SimConfig, tree) if "seed" not in tree else validate(Episode, tree)


@pytest.mark.parametrize("command", ["simulate", "solve", "generate", "sweep"])
def test_every_model_field_is_a_generated_flag(command: str) -> None:
    from bench.cli import command as group

    paths = set().union(*(model_paths(s.model, s.prefix) for s in sections(command)))
    generated = {leaf.path for s in sections(command) for leaf in mo.leaves(s)}
    assert paths <= generated and len(paths) > (30 if command == "simulate" else 2)
    cmd = group().get_command(None, command)  # type: ignore[arg-type]
    by_hand = {p.name for p in cmd.params if not str(p.name).startswith(("cfg__", "old__"))}
    assert by_hand - {"instance"} <= IO_OPTIONS[command]


@pytest.mark.parametrize("command", ["simulate", "solve", "generate", "sweep"])
def test_help_lists_every_field(command: str, cli: Runner, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("COLUMNS", "400")
    text = cli(command, "--help").out
    for s in sections(command):
        for leaf in mo.leaves(s):
            assert leaf.flags[0] in text, leaf.flags
            desc = (leaf.info.description or "").split()[:3]
            assert " ".join(desc) in " ".join(text.split()), leaf.path


def _leaves(command: str) -> list[tuple[str, mo.Leaf]]:
    return [(command, leaf) for s in sections(command) for leaf in mo.leaves(s)]


@pytest.mark.parametrize(
    ("command", "leaf"),
    [*_leaves("simulate"), *_leaves("solve")],
    ids=lambda x: x.path if isinstance(x, mo.Leaf) else x,
)
def test_every_field_is_reachable_from_the_cli_and_from_a_file(
    command: str,
    leaf: mo.Leaf,
    cli: Runner,
    captured: list[dict[str, Any]],
    small_file: Path,
    tmp_path: Path,
) -> None:
    given, expect = other_value(leaf)
    base = base_for(leaf.path)
    base_argv = [
        a
        for k, v in __import__("bench.config_file").config_file.flatten(base).items()
        for a in (mo._flag(k), str(v))
    ]
    r = cli(command, small_file, *base_argv, *as_argv(leaf, given))
    assert r.code == 0, r.err
    by_flag = captured[-1]
    file = tmp_path / "c.toml"
    file.write_text(toml_of(nest(leaf.path, given)))
    r = cli(command, small_file, "--config", file)
    assert r.code == 0, r.err
    by_file = captured[-1]
    if leaf.path == "seed":
        assert by_flag["seed"] == by_file["seed"] == expect
        return
    for tree in (by_flag, by_file):
        cfg = built(
            command,
            {k: v for k, v in tree.items() if k != "seed"} if command == "simulate" else tree,
        )
        assert read_back(cfg, leaf.path) == expect, (leaf.path, tree)


# a valid value other than the default of every field of generate's and sweep's models: (as
# given, as read back); the reachability test below fails for a field missing here
OTHER = {
    "generate": {
        "preset": ("small", "small"),
        "seed": (5, 5),
        "agents": (3, 3),
        "width": (14, 14),
        "height": (14, 14),
        "map": ("empty-32-32.map", "empty-32-32.map"),
        "stations_file": ("s.txt", "s.txt"),
        "lines": (12, 12),
        "tasks_per_line": (3, 3),
        "batches": (3, 3),
        "release_interval": (30, 30),
        "stations_per_type": (3, 3),
        "resupply_points": (1, 1),
        "blocked": (1, 1),
        "t_p": ("6:9", (6, 9)),
        "d_plus": ("6:9", (6, 9)),
        "d_minus": ("6:9", (6, 9)),
        "tau": ("6:9", (6, 9)),
        "capacity": (25, 25),
        "initial_stock": ("6:9", (6, 9)),
        "refill_time": (2, 2),
        "deadline_slack": (2.0, 2.0),
        "deadline_ref_agents": (3, 3),
    },
    "sweep": {
        "quick": (True, True),
        "workers": (1, 1),
        "scheduler": ("tcp://h:1", "tcp://h:1"),
        "db": ("s.sqlite", Path("s.sqlite")),
        "out": ("rep", Path("rep")),
        "report": (False, False),
        "mrta": ("greedy", "greedy"),
        "physics": ("strict", "strict"),
        "methods": ("greedy,sa", "greedy,sa"),
        "channel": ("C=4,S=2", "C=4,S=2"),
        "lease": (7.5, 7.5),
    },
}


@pytest.fixture
def run_options(monkeypatch: pytest.MonkeyPatch, small_file: Path) -> list[dict[str, Any]]:
    """What generate built (its GeneratorConfig) and what sweep ran with (its options, as
    the planning and the runner got them); neither generates nor runs anything."""
    from bench.cli import instances, sweep
    from bench.experiments.runner import Summary
    from instances.io import load_instance

    got: list[dict[str, Any]] = []

    def fake_make(cfg: Any, name: Any = None) -> Any:
        got.append(cfg.model_dump())
        return load_instance(small_file)

    def fake_planned(name: Any, config: Any, quick: bool, mrta: Any, physics: str, *rest: Any):
        methods, channel = rest
        got.append(dict(quick=quick, mrta=mrta, physics=physics, channel=channel))
        got[-1]["methods"] = None if methods is None else ",".join(methods)
        return sweep.get_sweep("smoke", quick=True)

    def fake_run(spec: Any, db: Path, out: Path | None, *rest: Any) -> Summary:
        got[-1].update(dict(zip(("workers", "scheduler", "lease"), rest, strict=True)))
        got[-1].update(db=db, out=out or sweep.DEFAULT_OUT, report=out is not None)
        return Summary(1, 1, 0, 0, 0.0, "")

    monkeypatch.setattr(instances, "make_instance", fake_make)
    monkeypatch.setattr(sweep, "_planned", fake_planned)
    monkeypatch.setattr(sweep, "_run_and_report", fake_run)
    return got


@pytest.mark.parametrize(
    ("command", "leaf"),
    [*_leaves("generate"), *_leaves("sweep")],
    ids=lambda x: x.path if isinstance(x, mo.Leaf) else x,
)
def test_every_generate_and_sweep_field_is_reachable_from_the_cli_and_from_a_file(
    command: str,
    leaf: mo.Leaf,
    cli: Runner,
    run_options: list[dict[str, Any]],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.chdir(tmp_path)  # sweep's store and report paths are relative
    given, expect = OTHER[command][leaf.path]
    base = {"map": "empty-32-32.map"} if leaf.path == "stations_file" else {}
    head = ["smoke"] if command == "sweep" else []
    base_argv = [a for k, v in base.items() for a in (mo._flag(k), str(v))]
    r = cli(command, *head, *base_argv, *as_argv(leaf, given))
    assert r.code == 0, r.err
    assert run_options[-1][leaf.path] == expect
    file = tmp_path / "c.toml"
    file.write_text(toml_of({**base, leaf.path: given}))
    file_flag = "--options" if command == "sweep" else "--config"
    r = cli(command, *head, file_flag, file)
    assert r.code == 0, r.err
    assert run_options[-1][leaf.path] == expect


def test_sweep_config_is_the_experiment_file_and_options_the_options(
    cli: Runner, tmp_path: Path
) -> None:
    """One spelling, one meaning: ``sweep --config`` is an experiment file (its grid), the
    options' file is ``--options``; each refuses the other's keys, naming the file."""
    options = tmp_path / "o.toml"
    options.write_text("workers = 1\n")
    r = cli("sweep", "--config", options, "--no-report", "--db", tmp_path / "s.sqlite")
    assert r.code == 2 and "o.toml" in r.err, r.err
    experiment = EXAMPLES / "my_experiment.toml"
    r = cli("sweep", "smoke", "--options", experiment)
    assert_one_line_error(r, "my_experiment.toml")


def test_flags_override_the_file(
    cli: Runner, captured: list[dict[str, Any]], small_file: Path, tmp_path: Path
) -> None:
    file = tmp_path / "c.toml"
    file.write_text("seed = 4\n[planner]\nradius = 3\nscheme = 'local'\n")
    assert cli("simulate", small_file, "--config", file, "--planner.radius", "1").code == 0
    assert captured[-1] == {"seed": 4, "planner": {"radius": 1, "scheme": "local"}}
    assert cli("simulate", small_file, "--config", file, "--radius", "5").code == 0
    assert captured[-1]["planner"]["radius"] == 5


@pytest.mark.parametrize(
    ("text", "needles"),
    [
        ("[planner]\nradios = 3\n", ["c.toml", "planner.radios"]),
        ("[planner]\nradius = 99\n", ["c.toml", "planner.radius", "64"]),
        ("seed = -1\n", ["c.toml", "seed"]),
        ("[assignment]\nmrta = 'greedy'\n[assignment.params]\nx = 1\n", ["params.x", "greedy"]),
        ("radius = \n", ["c.toml"]),
    ],
)
def test_a_bad_file_is_one_line_naming_file_and_key(
    cli: Runner, small_file: Path, tmp_path: Path, text: str, needles: list[str]
) -> None:
    file = tmp_path / "c.toml"
    file.write_text(text)
    assert_one_line_error(cli("simulate", small_file, "--config", file), *needles)


# ------------------------------------------------------------ methods own their parameters
@pytest.fixture
def examples_on_path(monkeypatch: pytest.MonkeyPatch) -> None:
    from bench.registry import METHODS

    monkeypatch.syspath_prepend(str(EXAMPLES))
    monkeypatch.setattr(METHODS, "_loaded", {})


PLUGIN = "my_method:METHOD"


def test_a_plugins_parameter_reaches_its_model(
    cli: Runner, small_file: Path, examples_on_path: None, tmp_path: Path
) -> None:
    r = cli("solve", small_file, "--method", PLUGIN, "--param", "bias=2.0", "--json")
    assert r.code == 0 and r.err == "", r.err
    assert (r.json()["bias"], r.json()["tries"]) == (2.0, 10)
    file = tmp_path / "s.toml"
    file.write_text(f"method = '{PLUGIN}'\n[params]\nbias = 3.5\ntries = 2\n")
    d = cli("solve", small_file, "--config", file, "--param", "tries=3", "--json").json()
    assert (d["bias"], d["tries"]) == (3.5, 3)


@pytest.mark.parametrize(
    ("param", "needles"),
    [
        ("bais=2.0", ["--param bais", "no parameter", "bias, tries"]),
        ("bias=x", ["--param bias", "valid number"]),
        ("bias=200", ["--param bias", "100"]),
        ("tries=0", ["--param tries", "1"]),
        ("bias", ["--param", "key=value"]),
    ],
)
def test_a_wrong_plugin_parameter_is_one_line(
    cli: Runner, small_file: Path, examples_on_path: None, param: str, needles: list[str]
) -> None:
    r = cli("solve", small_file, "--method", PLUGIN, "--param", param)
    assert_one_line_error(r, *needles)


def test_the_same_parameter_model_checks_offline_and_online(cli: Runner, small_file: Path) -> None:
    for argv in (("solve", small_file, "--method", "sa"), ("simulate", small_file, "--mrta", "sa")):
        assert_one_line_error(cli(*argv, "--param", "alpha=1.5"), "alpha", "less than 1")
        assert_one_line_error(cli(*argv, "--param", "alhpa=0.9"), "alhpa", "no parameter")
    off = cli("solve", small_file, "--method", "greedy", "--param", "x=1")
    on = cli("simulate", small_file, "--mrta", "greedy", "--param", "x=1")
    assert_one_line_error(off, "greedy has no parameter 'x'")
    assert_one_line_error(on, "greedy has no parameter 'x'")


# ------------------------------------------------------------------- old spellings
def _same(a: dict[str, Any], b: dict[str, Any]) -> bool:
    drop = ("runtime_s", "assign_cpu_s", "sa_time_s", "solver_wall_s")
    return {k: v for k, v in a.items() if k not in drop and not k.endswith("_s")} == {
        k: v for k, v in b.items() if k not in drop and not k.endswith("_s")
    }


@pytest.mark.parametrize(
    ("old", "new", "replacement"),
    [
        (
            ["solve", "--method", "sa", "--iterations", "30", "--alpha", "0.9"],
            ["solve", "--method", "sa", "--param", "iterations=30", "--param", "alpha=0.9"],
            "--param iterations=",
        ),
        (
            ["simulate", "--mrta", "greedy", "--sigma", "0.3", "--select", "2"],
            ["simulate", "--mrta", "greedy", "--channel", "model=independent,sigma=0.3,S=2"],
            "--channel model=independent",
        ),
        (
            ["simulate", "--mrta", "greedy", "--channel", "C=4,S=2,downlink=all"],
            ["simulate", "--mrta", "greedy", "--channel", "C=4,S=2", "--downlink", "all"],
            "--downlink",
        ),
    ],
)
def test_old_spellings_work_with_one_deprecation_line_each(
    cli: Runner, small_file: Path, old: list[str], new: list[str], replacement: str
) -> None:
    a = cli(old[0], small_file, *old[1:], "--json")
    b = cli(new[0], small_file, *new[1:], "--json")
    assert a.code == b.code == 0, a.err + b.err
    assert _same(a.json(), b.json())
    notes = [ln for ln in a.err.splitlines() if ln.startswith("note:")]
    assert notes and all("deprecated" in n for n in notes) and replacement in a.err
    assert not [ln for ln in b.err.splitlines() if "deprecated" in ln]


def test_old_assignment_fields_warn_and_move_into_params() -> None:
    from sim.config import SimConfig

    with pytest.warns(DeprecationWarning, match="mrta_iterations"):
        old = SimConfig(mrta="sa", mrta_iterations=200, mrta_time_limit=2.0)
    assert old == SimConfig(mrta="sa", params={"iterations": 200, "time_limit": 2.0})
    with pytest.warns(DeprecationWarning):
        nested = SimConfig(assignment={"mrta": "sa", "mrta_iterations": 5})
    assert nested.assignment.params == {"iterations": 5}


def test_generate_takes_a_config_file(cli: Runner, tmp_path: Path) -> None:
    file = tmp_path / "g.toml"
    file.write_text("preset = 'small'\nagents = 5\nt_p = [5, 7]\n")
    by_flags = cli("generate", "--preset", "small", "--agents", "3", "--t-p", "5:7").out
    assert cli("generate", "--config", file, "--agents", "3").out == by_flags
    file.write_text("agnts = 3\n")
    assert_one_line_error(cli("generate", "--config", file), "agnts", "unknown key")


def test_generated_signature_keeps_the_commands_own_parameters() -> None:
    from bench.cli.solve import solve_cmd

    names = list(inspect.signature(solve_cmd).parameters)
    assert names[:3] == ["instance", "as_json", "output"] and "tree" not in names
