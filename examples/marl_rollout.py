"""A random and an A*-driven rollout of the PettingZoo environment (``sim.marl``).

    python examples/marl_rollout.py [--instance FILE.json] [--scheme comm] [--seed 0]

Needs the optional group: ``pip install -e '.[marl]'``. The A*-driven rollout lets the
scheme's own policy (heuristics.policies) choose every agent's action, so its makespan is
the one ``agvbench simulate`` reports for the same instance, scheme and seed.
"""

from __future__ import annotations

import argparse

import numpy as np

from heuristics.policies import make_policy
from instances.generate import config_for, generate
from instances.io import load_instance
from sim.config import SimConfig
from sim.marl import AgvParallelEnv, parallel_env


def random_rollout(env: AgvParallelEnv, seed: int) -> tuple[int, float]:
    """Uniformly random actions until the episode ends (usually at the slot cap)."""
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    total = 0.0
    while env.agents:
        _, rew, *_ = env.step({a: int(rng.integers(0, 5)) for a in env.agents})
        total += sum(rew.values())
    return int(env.result().metrics["makespan"]), total


def astar_rollout(env: AgvParallelEnv, seed: int) -> tuple[int, float]:
    """The scheme's A* policy picks each action from the env's floor and goals."""
    env.reset(seed=seed)
    assert env.run is not None
    grid = env.run.grid
    policy = make_policy(env.inst, grid, env.cfg, env.gate)
    total = 0.0
    while env.agents:
        pos = list(env.floor.pos)
        desired = policy.decide(env.t, env.floor, env.goals)
        acts = {a: grid.action(pos[k], desired[k]) for k, a in enumerate(env.possible_agents)}
        _, rew, *_ = env.step(acts)
        total += sum(rew.values())
    return int(env.result(policy).metrics["makespan"]), total


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--instance", help="instance file (default: a small generated one)")
    ap.add_argument("--scheme", default="comm", choices=["uncontrolled", "local", "comm"])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--slot-cap", type=int, default=400, help="random rollouts rarely finish")
    a = ap.parse_args()
    inst = load_instance(a.instance) if a.instance else generate(config_for("small", seed=1))
    cfg = SimConfig(scheme=a.scheme, mrta="greedy", slot_cap=a.slot_cap)
    env = parallel_env(inst, cfg)
    for name, rollout in (("random", random_rollout), ("A*-driven", astar_rollout)):
        makespan, total = rollout(env, a.seed)
        print(f"{name:>9}: makespan {makespan} (cap {a.slot_cap}), team reward {total:.2f}")


if __name__ == "__main__":
    main()
