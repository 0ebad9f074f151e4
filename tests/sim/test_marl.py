"""The PettingZoo environment: API compliance, same episode as ``simulate`` under the A*
policy's actions, observations through the reception trace, documented rewards."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

pytest.importorskip(
    "pettingzoo", reason="the optional 'marl' group is not installed (pip install -e '.[marl]')"
)

from pettingzoo.test import parallel_api_test

from bench.compose import simulate
from heuristics.policies import make_policy
from instances.generate import config_for, generate
from instances.io import load_instance
from instances.model import Instance
from sim.config import SimConfig
from sim.marl import AgvParallelEnv, MarlConfig, parallel_env
from sim.observe import observe

TIMING = {"runtime_s", "planner_cpu_s", "assign_cpu_s"}


@pytest.fixture(scope="module")
def small() -> Instance:
    return generate(config_for("small", seed=1))


@pytest.mark.parametrize("scheme", ["comm", "local"])
def test_parallel_api(small: Instance, scheme: str) -> None:
    env = parallel_env(small, SimConfig(scheme=scheme, mrta="greedy", slot_cap=200))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        parallel_api_test(env, num_cycles=300)
    assert not [w for w in caught if "pettingzoo" in str(w.filename)]


def drive_with_astar(env: AgvParallelEnv, seed: int) -> tuple[dict[str, object], float]:
    """Run the env to its end with the scheme's own A* policy choosing every action."""
    env.reset(seed=seed)
    cfg = env.cfg
    policy = make_policy(env.inst, env.run.grid, cfg, env.gate)  # type: ignore[union-attr]
    total = 0.0
    while env.agents:
        pos = list(env.floor.pos)
        desired = policy.decide(env.t, env.floor, env.goals)
        grid = env.run.grid  # type: ignore[union-attr]
        acts = {a: grid.action(pos[k], desired[k]) for k, a in enumerate(env.possible_agents)}
        _, rew, _, _, _ = env.step(acts)
        total += sum(rew.values())
    return env.result(policy).metrics, total


def _same_as_simulate(inst: Instance, cfg: SimConfig, seed: int) -> dict[str, object]:
    got, _ = drive_with_astar(parallel_env(inst, cfg), seed)
    want = simulate(inst, cfg, seed).metrics
    assert set(want) - set(got) == {"scheme", "seed"}
    for key in sorted(set(want) - TIMING - {"scheme", "seed"}):
        assert got[key] == want[key], key
    return got


@pytest.mark.parametrize("physics", ["paper", "strict"])
@pytest.mark.parametrize("scheme", ["comm", "local", "uncontrolled"])
def test_astar_driven_env_is_the_simulate_episode_small(
    small: Instance, scheme: str, physics: str
) -> None:
    cfg = SimConfig(scheme=scheme, mrta="greedy", physics=physics)  # type: ignore[arg-type]
    _same_as_simulate(small, cfg, seed=3)


def test_astar_driven_env_is_the_simulate_episode_paper() -> None:
    from importlib import resources

    path = resources.files("instances").joinpath("sets", "paper", "paper-s0-k10.json")
    inst = load_instance(str(path))
    got = _same_as_simulate(inst, SimConfig(scheme="comm", mrta="greedy", sigma=0.3), seed=1)
    assert got["tasks_done"] == inst.n_tasks


def test_rewards_follow_the_documented_rule(small: Instance) -> None:
    marl = MarlConfig(slot_cost=0.0, collision_penalty=0.0, congestion_penalty=0.0)
    env = parallel_env(small, SimConfig(scheme="comm", mrta="greedy"), marl)
    metrics, total = drive_with_astar(env, seed=0)
    assert total == pytest.approx(small.n_tasks * marl.delivery_reward)
    env = parallel_env(small, SimConfig(scheme="comm", mrta="greedy"))
    metrics, total = drive_with_astar(env, seed=0)
    cost = 0.01 * small.n_agents * int(metrics["slots"])  # type: ignore[call-overload]
    assert total <= small.n_tasks - cost + 1e-9  # penalties only subtract


def test_observations_are_in_their_space_and_match_sensing(small: Instance) -> None:
    cfg = SimConfig(scheme="comm", mrta="greedy", radius=2)
    env = parallel_env(small, cfg)
    obs, _ = env.reset(seed=5)
    rng = np.random.default_rng(0)
    for _ in range(40):
        if not env.agents:
            break
        floor, grid = env.floor, env.run.grid  # type: ignore[union-attr]
        for k, a in enumerate(env.possible_agents):
            assert env.observation_space(a).contains(obs[a])
            seen = observe(grid, floor.pos, floor.last_action, k, cfg.radius)
            assert obs[a]["window"][1:].sum() == len(seen.neighbours)
            for _j, q, act in seen.neighbours:
                dy = grid.ys[q] - grid.ys[floor.pos[k]] + cfg.radius
                dx = grid.xs[q] - grid.xs[floor.pos[k]] + cfg.radius
                assert obs[a]["window"][1 + act, dy, dx] >= 1
        acts = {a: int(rng.integers(0, 5)) for a in env.agents}
        obs, *_ = env.step(acts)


def test_congestion_map_ages_with_the_reception_trace(small: Instance) -> None:
    """With a lossy uplink an AGV's map is the one of the last slot its uplink got through."""
    cfg = SimConfig(scheme="comm", mrta="greedy", sigma=0.6)
    env = parallel_env(small, cfg)
    obs, _ = env.reset(seed=2)
    last = [-1] * small.n_agents
    stale = 0
    for _ in range(60):
        if not env.agents:
            break
        t = env.t
        ok = env.gate.trace.uplink(t)
        for k, a in enumerate(env.possible_agents):
            if ok[k]:
                last[k] = t
            want = -1 if last[k] < 0 else t - last[k]
            assert int(obs[a]["map_age"][0]) == want
            stale += want > 0
        obs, *_ = env.step(dict.fromkeys(env.agents, 0))
    assert stale > 0  # the trace did lose uplinks, so some maps were stale


def test_example_rollouts_print_makespans(capsys: pytest.CaptureFixture[str]) -> None:
    import runpy
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parents[2] / "examples" / "marl_rollout.py"
    argv, sys.argv = sys.argv, [str(script), "--slot-cap", "120"]
    try:
        runpy.run_path(str(script), run_name="__main__")
    finally:
        sys.argv = argv
    out = capsys.readouterr().out
    assert "random: makespan 120" in out  # random walkers do not finish the small instance
    cfg = SimConfig(scheme="comm", mrta="greedy", slot_cap=120)
    want = simulate(generate(config_for("small", seed=1)), cfg, 0).metrics["makespan"]
    assert f"A*-driven: makespan {want} " in out
