"""Channel models (sim.channel_models) and the model field of ChannelConfig: each built-in
makes the trace the episode made before models existed; bad names and parameters are named."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from instances.errors import InputError
from instances.generate import config_for, generate
from instances.streams import Domain, stream
from sim.channel import ChannelConfig, parse_channel_spec
from sim.channel_models import ChannelModel, builtin_model, episode_channel
from sim.config import SimConfig
from sim.episode import build_trace
from sim.trace import ArrayTrace, IdealTrace, generate_trace, independent_error_trace
from sim.trace_io import save_trace
from tests.sim.trace_reference import CONFIGS, assert_same_trace, old_build_trace


@pytest.mark.parametrize("fields", CONFIGS)
@pytest.mark.parametrize("seed", [0, 7])
def test_default_models_give_the_old_traces(fields: dict[str, object], seed: int) -> None:
    inst = generate(config_for("small", seed=3, agents=5))
    cfg = SimConfig(slot_cap=700, **fields)
    old = old_build_trace(inst.n_agents, cfg, stream(seed, Domain.CHANNEL))
    assert_same_trace(build_trace(inst, cfg, stream(seed, Domain.CHANNEL)), old)


def test_the_episode_channel_names_its_model() -> None:
    assert episode_channel(SimConfig()).model == "ideal"
    lossy = episode_channel(SimConfig(sigma=0.2, select=3))
    assert (lossy.model, lossy.sigma, lossy.select) == ("independent", 0.2, 3)
    assert episode_channel(SimConfig(channel="C=5")).model == "contention"
    assert parse_channel_spec("mode=tdma").model == "tdma" == parse_channel_spec("model=tdma").mode


def test_independent_and_ideal_by_name_equal_the_uplink_fields() -> None:
    rng = np.random.default_rng
    by_name = builtin_model(parse_channel_spec("model=independent,sigma=0.4,S=2"))
    assert isinstance(by_name, ChannelModel)
    want = independent_error_trace(6, 300, 0.4, 2, rng(1))
    assert np.array_equal(by_name.trace(6, 300, rng(1)).ok, want.ok)  # type: ignore[attr-defined]
    assert builtin_model(parse_channel_spec("model=ideal")).trace(4, 9, rng(0)) == IdealTrace(4)


def test_the_file_model_replays_a_trace(tmp_path: Path) -> None:
    rec = generate_trace(ChannelConfig(3, 1, 2), 4, 50, np.random.default_rng(2))
    save_trace(rec, tmp_path / "t.npz")
    cfg = parse_channel_spec(f"model=file,path={tmp_path / 't.npz'},past_end=lost")
    tr = builtin_model(cfg).trace(4, 80, np.random.default_rng(9))
    assert isinstance(tr, ArrayTrace) and np.array_equal(tr.ok, rec.ok)
    assert not tr.uplink(60).any()  # past_end=lost
    with pytest.raises(InputError, match="has 4 AGVs"):
        builtin_model(cfg).trace(3, 80, np.random.default_rng(9))


def test_a_plugin_spec_keeps_its_parameters_and_round_trips() -> None:
    cfg = parse_channel_spec("model=mypkg.mod:Chan,p_bad=0.1,downlink=all,n=3")
    assert cfg.params == {"p_bad": "0.1", "n": "3"} and cfg.downlink == "all"
    assert parse_channel_spec(cfg.spec()) == cfg
    assert cfg.flat() == {"downlink": "all", "model": "mypkg.mod:Chan", "p_bad": "0.1", "n": "3"}
    with pytest.raises(InputError, match="plugin"):
        builtin_model(cfg)


def test_the_default_model_stays_out_of_a_sweep_dict() -> None:
    """A sweep's ``sim.channel`` dict (hashed into the run key) of a default-model spec is
    what the sweeps wrote before models existed."""
    assert parse_channel_spec("C=60,S=1,D=2").flat() == {"C": 60, "D": 2, "S": 1}
    assert parse_channel_spec("model=contention,C=60").flat() == {"C": 60}
    assert parse_channel_spec("mode=silent").flat() == {"model": "silent"}
    old = ChannelConfig(**{"channels": 4, "mode": "tdma", "sigma": 0.0})  # an old trace meta
    assert old.model == "tdma" and ChannelConfig(**old.to_dict()) == old
