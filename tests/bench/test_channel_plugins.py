"""Channel models through the registry: bench.compose draws each built-in's trace exactly as
the episode did before models existed; examples/my_channel.py, copied to a fresh directory,
runs through ``simulate --channel model=...`` and is listed as an entry point; a bad model
or parameter is one line naming the field."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bench.compose import channel_trace
from bench.experiments.runs import run
from bench.experiments.sweeps import expand, for_variant, get_sweep
from bench.registry import CHANNELS, channel_model
from instances.errors import InputError
from instances.generate import config_for, generate
from instances.streams import Domain, stream
from sim.channel import parse_channel_spec
from sim.config import SimConfig
from tests.bench.conftest import Runner, assert_one_line_error, example_dir
from tests.sim.trace_reference import CONFIGS, assert_same_trace, old_build_trace

GE = "my_channel:GilbertElliott"
INST = "gen:small,agents=4,seed=2"


@pytest.fixture
def plugin_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A directory holding only a copy of the example, made the current directory."""
    return example_dir("my_channel.py", tmp_path, monkeypatch)


@pytest.mark.parametrize("fields", CONFIGS)
def test_compose_draws_the_old_trace(fields: dict[str, object]) -> None:
    inst = generate(config_for("small", seed=1, agents=6))
    cfg = SimConfig(slot_cap=900, **fields)
    old = old_build_trace(inst.n_agents, cfg, stream(4, Domain.CHANNEL))
    assert_same_trace(channel_trace(inst, cfg, 4), old)


def test_every_builtin_model_is_registered_and_described() -> None:
    from sim.channel_config import BUILTIN_MODELS

    entries = {e.name: e for e in CHANNELS}
    assert set(BUILTIN_MODELS) <= set(entries)
    assert all(entries[n].description for n in BUILTIN_MODELS)
    for name in BUILTIN_MODELS:
        spec = "model=file,path=x.npz" if name == "file" else f"model={name},C=2"
        if name in ("ideal", "independent", "file"):
            spec = spec.replace(",C=2", "")
        assert callable(channel_model(parse_channel_spec(spec)).trace)


def test_gilbert_elliott_is_bursty_at_its_stationary_rate(plugin_dir: Path) -> None:
    model = channel_model(parse_channel_spec(f"model={GE},p_bad=0.1,p_good=0.2,loss_bad=1"))
    ok = model.trace(40, 20_000, np.random.default_rng(0)).ok  # type: ignore[attr-defined]
    lost = ~ok
    assert abs(lost.mean() - 0.1 / 0.3) < 0.02  # P(bad) = p_bad / (p_bad + p_good)
    stay = (lost[1:] & lost[:-1]).sum() / lost[:-1].sum()
    assert abs(stay - 0.8) < 0.02  # a loss is followed by a loss w.p. 1 - p_good


def test_the_example_runs_through_simulate(cli: Runner, plugin_dir: Path) -> None:
    argv = ["simulate", INST, "--mrta", "greedy", "--json", "--seed", "3"]
    spec = f"model={GE},p_bad=0.2,p_good=0.1"
    one = cli(*argv, "--channel", spec)
    assert one.code == 0, one.err
    m = one.json()
    assert m["tasks_done"] == m["n_tasks"] and 0 < m["uplink_success_rate"] < 0.8
    assert cli(*argv, "--channel", spec).json()["makespan"] == m["makespan"]  # seeded
    ideal = cli(*argv).json()
    assert ideal["uplink_success_rate"] == 1.0


def test_the_example_is_listed_as_an_entry_point(cli: Runner, plugin_dir: Path) -> None:
    """Installed as an entry point (a dist-info on the path, as pip would write it), the
    model is listed by ``agvbench methods`` and runs under its entry-point name."""
    info = plugin_dir / "my_channel-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: my-channel\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(f"[agvbench.channels]\ngilbert = {GE}\n")
    rows = cli("methods", "--json").json()
    assert {"kind": "channel", "name": "gilbert", "ref": GE} in [
        {k: r[k] for k in ("kind", "name", "ref")} for r in rows
    ]
    r = cli("simulate", INST, "--mrta", "greedy", "--json", "--channel", "model=gilbert")
    assert r.code == 0 and r.json()["uplink_success_rate"] < 1.0, r.err


@pytest.mark.parametrize(
    ("spec", "needles"),
    [
        ("model=bogus", ["model", "unknown channel model 'bogus'"]),
        ("model=nomodule_xyz:Chan", ["model", "nomodule_xyz"]),
        ("model=my_channel:Nope", ["model", "no attribute"]),
        ("model=my_channel:np", ["model", "neither"]),  # a module, not a model
        ("model=my_channel:ArrayTrace", ["model", "neither"]),
        (
            "model=my_channel:np.ones",
            ["model", "my_channel:np.ones", "making its channel model raised TypeError"],
        ),
        (f"model={GE},p_bad=2", ["p_bad", "less than or equal"]),
        (f"model={GE},colour=2", ["colour"]),
        (f"model={GE},C=4", ["channels", "does not use"]),
        ("model=ideal,sigma=0.1", ["sigma", "does not use"]),
        ("model=file", ["path"]),
    ],
)
def test_bad_models_are_one_line(
    cli: Runner, plugin_dir: Path, spec: str, needles: list[str]
) -> None:
    r = cli("simulate", INST, "--mrta", "greedy", "--channel", spec)
    assert_one_line_error(r, *needles)


def test_a_model_whose_trace_is_not_a_trace(
    plugin_dir: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (plugin_dir / "bad_chan.py").write_text(
        "class NoArgs:\n    def trace(self):\n        return None\n\n"
        "class Wrong:\n    def trace(self, k, n, rng):\n        return [k, n]\n"
    )
    inst = generate(config_for("small", seed=1, agents=3))
    with pytest.raises(InputError, match="not a channel model"):
        channel_model(parse_channel_spec("model=bad_chan:NoArgs"))
    cfg = SimConfig(channel="model=bad_chan:Wrong")
    with pytest.raises(InputError, match="not a reception trace"):
        channel_trace(inst, cfg, 0)


# ------------------------------------------------------------------ the channel sweep


def test_the_default_channel_sweep_plans_stored_runs() -> None:
    """The default channel (C=60,S=1,D=2) plans exactly runs that Fig. 7 and Fig. 5 plan
    (same keys: the default model never enters a key), under the plain variant."""
    sweep = get_sweep("channel", quick=True)
    assert sweep.variant == "quick"
    others = {s.key for name in ("fig5", "fig7") for s in expand(get_sweep(name, quick=True))}
    assert {s.key for s in expand(sweep)} <= others
    assert get_sweep("channel", quick=True, channel_spec="model=contention,C=60,D=2,S=1") == sweep


def test_the_example_through_the_channel_sweep(plugin_dir: Path) -> None:
    spec = f"model={GE},p_bad=0.2"
    sweep = get_sweep("channel", quick=True, mrta="greedy", channel_spec=spec)
    assert sweep.variant == f"quick+greedy+channel={spec}"
    assert for_variant("channel", sweep.variant).metrics == sweep.metrics
    runs = expand(sweep)
    mine = [s for s in runs if s.point["scheme"] == f"comm {spec}"]
    assert len(mine) == 9 and mine[0].config["sim"]["channel"] == {"model": GE, "p_bad": "0.2"}
    first = min(mine, key=lambda s: s.config["instance"]["agents"])
    m = run(first.kind, first.config, first.seed)
    assert m["tasks_done"] == m["n_tasks"] and m["uplink_success_rate"] < 0.9


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        (["channel", "--channel", "model=bogus"], ["model", "bogus"]),
        (["channel", "--channel", f"model={GE},p_bad=x"], ["p_bad"]),
        (["channel", "--channel", "C=0"], ["channels"]),
        (["fig5", "--channel", "C=4"], ["--channel", "channel sweep"]),
    ],
)
def test_bad_sweep_channels_are_one_line(
    cli: Runner, plugin_dir: Path, argv: list[str], needles: list[str]
) -> None:
    assert_one_line_error(cli("sweep", *argv, "--quick", "--db", "/nonexistent/x.db"), *needles)


@pytest.mark.slow
def test_the_example_through_the_sweep_cli(cli: Runner, plugin_dir: Path) -> None:
    spec = f"model={GE},p_bad=0.2"
    argv = ["--quick", "--mrta", "greedy", "--workers", "2", "--db", "c.sqlite", "--out", "rep"]
    r = cli("sweep", "channel", *argv, "--channel", spec)
    assert r.code == 0, r.err
    md = (plugin_dir / "rep" / "channel.md").read_text()
    assert f"comm {spec}" in md and "comm ideal" in md and "local" in md


def test_a_plugin_trace_is_recorded_and_replayed(cli: Runner, plugin_dir: Path) -> None:
    """``channel trace --channel`` records any model; ``model=file`` replays it exactly as
    ``--trace`` does."""
    spec = f"model={GE},p_bad=0.3"
    w = cli("channel", "trace", "-o", "ge.npz", "-K", "4", "--slots", "900", "--channel", spec)
    assert w.code == 0, w.err
    info = cli("channel", "inspect", "ge.npz", "--json").json()
    assert info["channel"]["model"] == GE and info["uplink_rate"] < 0.9 and "p_success" not in info
    argv = ["simulate", INST, "--mrta", "greedy", "--json"]
    by_file = cli(*argv, "--channel", "model=file,path=ge.npz").json()
    by_flag = cli(*argv, "--trace", "ge.npz").json()
    assert {k: v for k, v in by_file.items() if not k.endswith("_s")} == {
        k: v for k, v in by_flag.items() if not k.endswith("_s")
    }
    both = cli("channel", "trace", "-o", "x.npz", "-C", "4", "--channel", "model=ideal")
    assert_one_line_error(both, "--channel", "not both")
