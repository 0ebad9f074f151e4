"""The navigation schemes' results are unchanged by speed work: whole episodes (metrics, the
event log and the positions) pinned to values computed before the comm policy's per-slot
bookkeeping was batched (tests/sim/golden_episodes.json). Timings (``*_s``) are left out.

The cases cover the three schemes, the ideal and lossy channels (independent errors and a
contention channel), both downlinks, both physics and K in {5, 20, 60}.

A change that is meant to alter results regenerates the file and says so in its commit:
``AGVBENCH_GOLDEN=write .venv/bin/python -m pytest tests/sim/test_golden_episodes.py``.
"""

from __future__ import annotations

import hashlib
import json
import os
from functools import cache
from pathlib import Path
from typing import Any

import pytest

from bench.compose import simulate
from instances.generate import config_for, generate
from instances.model import Instance
from sim.config import SimConfig

GOLDEN = Path(__file__).with_name("golden_episodes.json")

LOSSY = {"sigma": 0.3}
CONTENTION = {"channel": "C=8,S=2,D=2,sigma=0.1"}
#: (name, K, episode seed, SimConfig fields beyond record_events)
CASES: list[tuple[str, int, int, dict[str, Any]]] = [
    ("k5-comm-ideal", 5, 0, {"scheme": "comm"}),
    ("k5-comm-lossy", 5, 1, {"scheme": "comm", **LOSSY}),
    ("k5-comm-sa", 5, 2, {"scheme": "comm", "mrta": "sa", "params": {"iterations": 200}}),
    ("k5-local", 5, 0, {"scheme": "local"}),
    ("k5-uncontrolled", 5, 0, {"scheme": "uncontrolled"}),
    ("k20-comm-ideal", 20, 0, {"scheme": "comm"}),
    ("k20-comm-lossy", 20, 3, {"scheme": "comm", **LOSSY}),
    ("k20-comm-lossy-all", 20, 3, {"scheme": "comm", "downlink": "all", **LOSSY}),
    ("k20-comm-contention", 20, 4, {"scheme": "comm", **CONTENTION}),
    ("k20-comm-strict", 20, 0, {"scheme": "comm", "physics": "strict", "slot_cap": 300, **LOSSY}),
    ("k20-comm-memoryless", 20, 5, {"scheme": "comm", "local_memory": 0}),
    ("k20-comm-fallback", 20, 7, {"scheme": "comm", "channel": "C=1,S=1,D=25,fallback=local"}),
    ("k20-local", 20, 0, {"scheme": "local"}),
    ("k20-local-r1", 20, 1, {"scheme": "local", "radius": 1}),
    ("k20-local-strict", 20, 2, {"scheme": "local", "physics": "strict", "slot_cap": 300}),
    ("k20-uncontrolled", 20, 0, {"scheme": "uncontrolled"}),
    ("k60-comm-ideal", 60, 0, {"scheme": "comm"}),
    ("k60-comm-lossy", 60, 6, {"scheme": "comm", **LOSSY}),
    ("k60-local", 60, 0, {"scheme": "local"}),
]


@cache
def _instance(agents: int) -> Instance:
    return generate(config_for("paper", agents=agents, seed=0))


def _digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()[:16]


def _episode(agents: int, seed: int, fields: dict[str, Any]) -> dict[str, Any]:
    cfg = SimConfig(**{"mrta": "greedy", "record_events": True, **fields})
    res = simulate(_instance(agents), cfg, seed)
    assert res.events is not None and res.positions is not None
    metrics = {k: v for k, v in sorted(res.metrics.items()) if not k.endswith("_s")}
    return {
        "metrics": metrics,
        "per_agent": _digest(json.dumps(res.per_agent, sort_keys=True).encode()),
        "events": _digest(json.dumps(res.events, sort_keys=True, default=str).encode()),
        "positions": _digest(res.positions.astype("int64").tobytes()),
    }


def _golden() -> dict[str, Any]:
    return json.loads(GOLDEN.read_text()) if GOLDEN.exists() else {}


@pytest.mark.parametrize(("name", "agents", "seed", "fields"), CASES, ids=[c[0] for c in CASES])
def test_episode_matches_the_golden_values(
    name: str, agents: int, seed: int, fields: dict[str, Any]
) -> None:
    got = _episode(agents, seed, fields)
    if os.environ.get("AGVBENCH_GOLDEN") == "write":
        golden = _golden()
        golden[name] = got
        GOLDEN.write_text(json.dumps(golden, indent=1, sort_keys=True) + "\n")
        pytest.skip("golden value rewritten")
    assert got == _golden()[name], name
