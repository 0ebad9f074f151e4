"""Side-by-side solve times of the exact models on an instance set (markdown table).

    python -m bench.exact_table                       # the shipped small set, both models
    python -m bench.exact_table --threads 2 -o table.md
    python -m bench.exact_table --lines 8 10 --agents 2 3 --seeds 0 1   # generated, harder

Each instance is solved once per model with the given limits; the table gives status,
makespan, bound and wall time, the greedy makespan and whether the proven optima agree.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
from collections.abc import Iterator
from pathlib import Path

from instances.generate import config_for, generate
from instances.greedy import solve_greedy
from instances.io import load_instance
from instances.model import Instance
from instances.result import Result
from models.cpsat import solve_cpsat
from models.milp import solve_milp
from models.params import ExactParams

SMALL = Path(__file__).resolve().parent.parent / "instances" / "sets" / "small"


def _files(set_dir: Path) -> list[Path]:
    manifest = set_dir / "manifest.json"
    if manifest.exists():
        entries = json.loads(manifest.read_text())["files"]
        entries.sort(key=lambda e: (e["tasks"], e["agents"], e["seed"]))
        return [set_dir / e["file"] for e in entries]
    return sorted(set_dir.glob("*.json"))


def _instances(args: argparse.Namespace) -> Iterator[tuple[str, Instance]]:
    if not args.lines:
        for path in _files(args.set_dir):
            yield path.stem, load_instance(path)
        return
    for lines in args.lines:
        for k in args.agents:
            for seed in args.seeds:
                inst = generate(config_for("small", agents=k, lines=lines, seed=seed))
                yield f"small-s{seed}-k{k}-m{inst.n_tasks} (generated)", inst


def _cell(r: Result) -> str:
    bound = "-" if r.bound is None else f"{r.bound:g}"
    return f"{r.status} | {r.makespan} | {bound} | {r.runtime_s:.2f}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--set-dir", type=Path, default=SMALL, help="folder of instance files")
    ap.add_argument("--threads", type=int, default=1, help="solver threads")
    ap.add_argument("--cpsat-limit", type=float, default=10.0, help="CP-SAT time limit (s)")
    ap.add_argument("--milp-limit", type=float, default=60.0, help="MILP time limit (s)")
    ap.add_argument(
        "--lines",
        type=int,
        nargs="*",
        help="generate the small preset with these "
        "line counts (2 tasks each) instead of reading --set-dir",
    )
    ap.add_argument("--agents", type=int, nargs="*", default=[2, 3, 4], help="K values (generated)")
    ap.add_argument("--seeds", type=int, nargs="*", default=[0, 1], help="seeds (generated)")
    ap.add_argument("-o", "--output", type=Path, help="also write the table to this file")
    args = ap.parse_args(argv)
    rows = [
        "| instance | K | tasks | greedy | CP-SAT status | makespan | bound | s "
        "| MILP status | makespan | bound | s | agree |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    worst = {"cpsat": 0.0, "milp": 0.0}
    for name, inst in _instances(args):
        g = solve_greedy(inst)
        a = solve_cpsat(inst, ExactParams(time_limit=args.cpsat_limit, threads=args.threads))
        b = solve_milp(inst, ExactParams(time_limit=args.milp_limit, threads=args.threads))
        worst["cpsat"] = max(worst["cpsat"], a.runtime_s)
        worst["milp"] = max(worst["milp"], b.runtime_s)
        agree = "yes" if a.status == b.status == "optimal" and a.makespan == b.makespan else "NO"
        rows.append(
            f"| {name} | {inst.n_agents} | {inst.n_tasks} | {g.makespan} | "
            f"{_cell(a)} | {_cell(b)} | {agree} |"
        )
        print(rows[-1], file=sys.stderr, flush=True)
    rows.append("")
    rows.append(
        f"Slowest: CP-SAT {worst['cpsat']:.2f} s, MILP {worst['milp']:.2f} s "
        f"(threads={args.threads}, {platform.python_implementation()} "
        f"{platform.python_version()})."
    )
    text = "\n".join(rows)
    print(text)
    if args.output:
        args.output.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
