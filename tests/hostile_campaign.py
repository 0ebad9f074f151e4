"""A campaign of hostile input through the real ``agvbench`` binary (issue 28's Done-when).

Run from the repository root (minutes; two cases at a time by default)::

    .venv/bin/python tests/hostile_campaign.py --workers 2 --json results/hostile-campaign.json

Each case is a command line of one kind (``flags``, ``files``, ``plugins``, ``stores``,
``writers``, ``sizes``) run in a fresh scratch folder holding copies of the fixtures (a small
instance, a plan, maps, a results store, plugins, a FIFO standing in for every special file),
or, for ``env``, one action or configuration given to the PettingZoo env. A case fails on:

- ``traceback``: "Traceback" in its output;
- ``exit70``: an exit code outside 0, 1, 2 (70 is agvbench's internal error; a signal too);
- ``damaged``: a fixture file whose bytes, type or mode changed (the FIFO replaced by a file,
  an input overwritten, a refused store rewritten), or a new file left by a failed command;
- ``hang``: no answer within ``--timeout`` seconds (60).

``env`` cases fail when the env raises anything but the clear exceptions it documents
(ValueError, TypeError, RuntimeError and pydantic's ValidationError) or takes a non-action.
The cases are drawn from one seed (``--seed``) with numpy's Generator: the same seed gives
the same cases. ``tests/bench/test_hostile_campaign.py`` runs it (slow) and checks the draw.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import sqlite3
import stat
import subprocess
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import closing
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SETS = ROOT / "instances" / "sets"
MAPS = ROOT / "instances" / "maps"
SMALL = SETS / "small" / "small-s0-k2-m4.json"
KINDS = ("flags", "files", "plugins", "stores", "writers", "sizes", "env")
DEFAULT_COUNTS = {
    "flags": 380,
    "files": 260,
    "plugins": 90,
    "stores": 70,
    "writers": 170,
    "sizes": 60,
    "env": 120,
}
# leaf commands whose valid default work takes minutes: only values outside a flag's range
# (refused before any work) are drawn for them
SLOW = ("demo", "table", "channel repro", "references", "generate-set", "site", "sweep", "mapd")


@dataclass
class Case:
    kind: str
    argv: list[str]  # agvbench's arguments; for env: [what, value]
    note: str = ""


@dataclass
class Outcome:
    case: Case
    code: int | None
    seconds: float
    failures: list[str] = field(default_factory=list)
    err_tail: str = ""


# ------------------------------------------------------------------------------ fixtures
PLUGIN = (Path(__file__).parent / "hostile_plugin.py").read_text()


def build_fixtures(base: Path) -> None:
    """The files every case starts from (copied into its own folder)."""
    base.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(SMALL, base / "small.json")
    shutil.copyfile(MAPS / "warehouse.map", base / "warehouse.map")
    shutil.copyfile(MAPS / "warehouse.map.pd", base / "warehouse.map.pd")
    shutil.copyfile(MAPS / "room-32-32-4.map", base / "room.map")
    (base / "hostile_plug.py").write_text(PLUGIN)
    (base / "broken_syntax.py").write_text("def f(:\n    pass\n")
    (base / "raises_on_import.py").write_text("raise RuntimeError('at import')\n")
    (base / "exits_on_import.py").write_text("import sys\nsys.exit(3)\n")
    (base / "notes.txt").write_text("hello\n")
    (base / "adir").mkdir(exist_ok=True)
    env = {**os.environ, "MPLBACKEND": "Agg"}
    run = [str(agvbench())]
    subprocess.run([*run, "solve", "small.json", "--method", "greedy", "-o", "plan.json"],
                   cwd=base, env=env, check=True, capture_output=True, timeout=300)  # fmt: skip
    subprocess.run([*run, "sweep", "smoke", "--quick", "--workers", "1", "--no-report", "--db",
                    "store.sqlite"], cwd=base, env=env, check=True, capture_output=True,
                   timeout=600)  # fmt: skip
    for side in ("-wal", "-shm"):
        (base / f"store.sqlite{side}").unlink(missing_ok=True)


def agvbench() -> Path:
    return Path(sys.executable).with_name("agvbench")


# ------------------------------------------------------------------------------ the draws
def flag_cases(rng: np.random.Generator, n: int) -> list[Case]:
    """A numeric option of a leaf command given a value outside its documented range, a
    non-number, or (fast commands only) a hostile value that may be in range."""
    from bench.cli import command
    from bench.cli.limits import numeric_kind, range_of

    leaves: list[tuple[str, Any]] = []

    def walk(cmd: Any, path: tuple[str, ...]) -> None:
        if hasattr(cmd, "commands"):
            for name, sub in cmd.commands.items():
                walk(sub, (*path, name))
        else:
            leaves.append((" ".join(path), cmd))

    walk(command().load_all(), ())
    options = []
    for name, cmd in leaves:
        for p in cmd.params:
            if p.param_type_name != "option" or p.is_flag or p.name == "help":
                continue
            kind = numeric_kind(p) or (str if _is_text(p) and name not in WRITES_REPO else None)
            if kind is not None:
                flag = max(p.opts, key=len)
                r = range_of(name, flag, kind) if kind is not str else None
                options.append((name, cmd, flag, kind, r))
    by_command: dict[str, list[Any]] = {}
    for o in options:
        by_command.setdefault(o[0], []).append(o)
    names = sorted(by_command)
    out = []
    for _ in range(n):  # a command, then one of its options: every command is reached
        mine = by_command[names[int(rng.integers(len(names)))]]
        name, cmd, flag, kind, r = mine[int(rng.integers(len(mine)))]
        values = ["abc", "", "1e999" if kind is float else "1.5", "99999999999999999999"]
        if kind is str:
            values = list(HOSTILE_TEXT)
        if r is not None:
            lo = r.lo if r.open_lo else r.lo - 1
            values += [_num(lo, kind), _num(r.hi * 10 + 1, kind), _num(-r.hi - 1, kind)]
        if kind is float:
            values += ["nan", "inf", "-inf", "1e308", "-1e308"]
        fast = not any(name == s or name.startswith(s + " ") for s in SLOW)
        if fast and kind is not str:
            values += ["0", "-1", "2147483648", "1e-320" if kind is float else "7", "\u0663"]
        elif fast:
            values += ["0", "1:10000000", "5:1", "C=99999999999999999999", "\u0663"]
        value = values[int(rng.integers(len(values)))]
        out.append(Case("flags", [*name.split(), *_required(name, cmd), flag, value]))
    return out


# commands that write into the shipped sets: only numbers outside their ranges for them
WRITES_REPO = ("generate-set", "references")
# values no option takes (a list, a spec, a name); slow commands get only these
HOSTILE_TEXT = ("", " ", "1,,2", "bogus-x", "x=1,=", "99999999999999999999", "nan", ",", "-",
                "n" * 3000, "a\tb")  # fmt: skip


def _is_text(param: Any) -> bool:
    """A free-text option (a name, a list, a spec), not a path or a choice."""
    import typing

    desc = getattr(param, "type_descriptor", None)
    if desc is None:
        return False
    args = [a for a in typing.get_args(desc.annotation) if a is not type(None)]
    t = args[0] if len(args) == 1 else desc.annotation
    return t is str


def _num(x: float, kind: type) -> str:
    if kind is int:
        return str(int(x))
    return repr(float(x))


def _required(name: str, cmd: Any) -> list[str]:
    """Valid values of the command's required arguments (so the flag is what is judged)."""
    if name == "mapd":
        return ["warehouse.map", "--pd", "warehouse.map.pd"]
    out = []
    for p in cmd.params:
        if p.param_type_name == "argument" and p.required:
            out.append("plan.json" if (p.name or "") == "plan" else "small.json")
        elif p.param_type_name == "option" and p.required:
            out += [max(p.opts, key=len), "out-dir" if "out" in (p.name or "") else "1"]
    if name in ("evaluate",):
        out.append("plan.json")
    return out


READERS = (
    ["validate", "{f}"],
    ["inspect", "{f}"],
    ["solve", "{f}", "--method", "greedy"],
    ["simulate", "{f}", "--mrta", "greedy"],
    ["evaluate", "{f}", "plan.json"],
    ["solve", "{f}", "--method", "cpsat", "--time-limit", "5"],
)


def _instance_mutations() -> list[tuple[str, Callable[[dict[str, Any]], Any]]]:
    def task0(d: dict[str, Any]) -> dict[str, Any]:
        return d["batches"][0]["lines"][0]["tasks"][0]

    def setter(get: Callable[[dict[str, Any]], dict[str, Any]], key: str, v: Any) -> Any:
        def edit(d: dict[str, Any]) -> dict[str, Any]:
            get(d)[key] = v
            return d

        return edit

    out: list[tuple[str, Callable[[dict[str, Any]], Any]]] = []
    hostile = [2**63, 2**64, 10**30, -1, -(2**63) - 1, 1e30, 1.5, "7", None, True, [], {}]
    for key in ("t_p", "deadline", "tau", "d_plus", "d_minus", "pickup", "delivery", "id"):
        for v in hostile:
            out.append((f"task.{key}={v!r}", setter(task0, key, v)))
    for key in ("capacity", "stock", "id"):
        for v in hostile:
            out.append((f"agent.{key}={v!r}", setter(lambda d: d["agents"][0], key, v)))
    for key in ("width", "height", "version"):
        for v in (0, 1, 1025, 2**63, 1.0, "1", None, -3):
            out.append((f"{key}={v!r}", setter(lambda d: d, key, v)))
    for v in (2**63, -5, 1e9 + 1, "x"):
        out.append((f"refill_time={v!r}", setter(lambda d: d["params"], "refill_time", v)))
    out.append(("name=3000 chars", setter(lambda d: d, "name", "n" * 3000)))
    return out


def _raw_mutations(text: str, rng: np.random.Generator) -> list[tuple[str, str | bytes]]:
    cut = int(rng.integers(1, len(text)))
    flip = bytearray(text.encode())
    for _ in range(4):
        flip[int(rng.integers(len(flip)))] = int(rng.integers(256))
    return [
        ("empty", ""),
        ("null", "null"),
        ("list", "[]"),
        ("truncated", text[:cut]),
        ("byte-flipped", bytes(flip)),
        ("duplicate width", text.replace('"width":', '"width": 999, "width":', 1)),
        ("duplicate format", text.replace('"format":', '"format": "x", "format":', 1)),
        ("NaN literal", text.replace('"t_p": ', '"t_p": NaN, "x": ', 1)),
        ("deep nesting", "[" * 200_000 + "]" * 200_000),
        ("BOM", "\ufeff" + text),
        ("utf-16", text.encode("utf-16")),
        ("arabic digit key", text.replace('"resupply": [', '"resupply": [["\u0663", 1], ', 1)),
        ("binary", bytes(rng.integers(0, 256, 4096, dtype=np.uint8))),
    ]


MAP_TEXTS = {
    "no header": "....\n....\n",
    "width 5000": "type octile\nheight 4\nwidth 5000\nmap\n" + "." * 5000 + "\n",
    "arabic width": "type octile\nheight 4\nwidth \u0664\nmap\n....\n....\n....\n....\n",
    "short rows": "type octile\nheight 4\nwidth 4\nmap\n..\n..\n",
    "odd chars": "type octile\nheight 2\nwidth 2\nmap\n\u00e9\u00e9\n..\n",
    "walled": "type octile\nheight 3\nwidth 5\nmap\n...@.\n...@.\n...@.\n",
    "negative": "type octile\nheight -4\nwidth 4\nmap\n",
    "empty": "",
}


def file_cases(rng: np.random.Generator, n: int) -> list[Case]:
    """Mutated instance files through every reader; mutated .map and .pd files."""
    text = SMALL.read_text()
    muts = _instance_mutations()
    out = []
    for _ in range(n):
        pick = rng.random()
        if pick < 0.55:
            label, edit = muts[int(rng.integers(len(muts)))]
            doc = edit(json.loads(text))
            body: str | bytes = json.dumps(doc)
        elif pick < 0.85:
            raws = _raw_mutations(text, rng)
            label, body = raws[int(rng.integers(len(raws)))]
        else:
            label = list(MAP_TEXTS)[int(rng.integers(len(MAP_TEXTS)))]
            reader = (
                ["generate", "--map", "{f}", "-o", "out.json"]
                if rng.random() < 0.5
                else ["mapd", "warehouse.map", "--pd", "{f}", "--agents", "5", "--tasks", "5"]
            )
            out.append(Case("files", reader, note=f"write:{_hex(MAP_TEXTS[label])}|map {label}"))
            continue
        reader = READERS[int(rng.integers(len(READERS)))]
        out.append(Case("files", list(reader), note=f"write:{_hex(body)}|{label}"))
    return out


def _hex(body: str | bytes) -> str:
    raw = body.encode() if isinstance(body, str) else body
    return raw.hex()


PLUGIN_CALLS = (
    (["solve", "small.json", "--method"], "hostile_plug:{a}", ("ret42", "retnone", "retstr",
     "raises", "exits", "recurses", "memory", "NoneAssigner", "ListAssigner", "RaisingAssigner",
     "NOT_CALLABLE", "missing_attr", "exits_quietly", "interrupts", "booms", "ExitingAssigner")),
    (["simulate", "small.json", "--mrta"], "hostile_plug:{a}", ("NoneAssigner", "ListAssigner",
     "RaisingAssigner", "ret42", "NOT_CALLABLE", "ExitingAssigner")),
    (["simulate", "small.json", "--mrta", "greedy", "--scheme"], "hostile_plug:{a}",
     ("scheme42", "float_moves", "short_moves", "far_moves", "bad_stats", "NOT_CALLABLE",
      "exits_making_scheme", "exiting_moves", "exiting_stats", "bad_per_agent")),
    (["simulate", "small.json", "--mrta", "greedy", "--channel"], "model=hostile_plug:{a}",
     ("WrongShape", "TraceRaises", "TraceNone", "ret42", "TraceExits", "ChannelExitsOnInit")),
    (["solve", "small.json", "--method"], "{a}", ("os:system", "builtins:print", "sys:exit",
     "broken_syntax:f", "raises_on_import:f", "no_such_module:f", "hostile_plug:", ":f",
     "json:loads", "subprocess:Popen", "exits_on_import:f")),
    (["mapd", "warehouse.map", "--pd", "warehouse.map.pd", "--agents", "3", "--tasks", "3",
      "--method"], "hostile_plug:{a}", ("mapd_exits", "ret42", "NOT_CALLABLE", "raises",
     "mapd_junk", "mapd_far", "mapd_bad_assign", "mapd_bad_stats")),
)  # fmt: skip


def plugin_cases(rng: np.random.Generator, n: int) -> list[Case]:
    out = []
    for _ in range(n):
        argv, spec, attrs = PLUGIN_CALLS[int(rng.integers(len(PLUGIN_CALLS)))]
        a = attrs[int(rng.integers(len(attrs)))]
        out.append(Case("plugins", [*argv, spec.format(a=a)]))
    return out


STORE_EDITS = ("flip", "truncate", "empty", "text", "foreign", "nan-rows", "null-rows", "abc-rows",
               "inf-rows", "as-is", "readonly-dir")  # fmt: skip
STORE_CALLS = (
    ["report", "--db", "{s}", "--out", "rep"],
    ["report", "--db", "{s}", "--out", "rep", "--json"],
    ["sweep", "smoke", "--quick", "--workers", "1", "--no-report", "--db", "{s}"],
    ["site", "--out", "site", "--sets", "small", "--no-pictures", "--store", "{s}"],
)


def store_cases(rng: np.random.Generator, n: int) -> list[Case]:
    out = []
    for _ in range(n):
        edit = STORE_EDITS[int(rng.integers(len(STORE_EDITS)))]
        # sweeps and sites take seconds: a quarter of the draws
        calls = STORE_CALLS if rng.random() < 0.25 else STORE_CALLS[:2]
        call = calls[int(rng.integers(len(calls)))]
        seed = int(rng.integers(2**31))
        out.append(Case("stores", list(call), note=f"store:{edit}:{seed}"))
    return out


WRITERS = (
    ["generate", "--preset", "small", "-o", "{t}"],
    ["solve", "small.json", "--method", "greedy", "-o", "{t}"],
    ["simulate", "small.json", "--mrta", "greedy", "--events", "{t}"],
    ["simulate", "small.json", "--mrta", "greedy", "--animate", "{t}"],
    ["channel", "trace", "-K", "3", "--slots", "10", "-o", "{t}"],
    ["channel", "analytic", "-K", "2:4", "--csv", "{t}"],
    ["channel", "analytic", "-K", "2:4", "--plot", "{t}"],
    ["table", "reference-gaps", "--sets", "small", "-o", "{t}"],
    ["report", "--db", "store.sqlite", "--out", "{t}"],
    ["report", "--db", "store.sqlite", "--reproduction", "{t}"],
    ["mapd", "warehouse.map", "--pd", "warehouse.map.pd", "--agents", "3", "--tasks", "3",
     "--paths", "{t}"],
    ["site", "--out", "{t}", "--sets", "small", "--no-pictures", "--store", "notes.txt"],
)  # fmt: skip
TARGETS = ("pipe.json", "adir", "small.json", "plan.json", "store.sqlite", "n" * 300 + ".json",
           "missing/deeper/x.json", "ro/x.json", "notes.txt", "warehouse.map")  # fmt: skip


def writer_cases(rng: np.random.Generator, n: int) -> list[Case]:
    out = []
    for _ in range(n):
        w = WRITERS[int(rng.integers(len(WRITERS)))]
        t = TARGETS[int(rng.integers(len(TARGETS)))]
        out.append(Case("writers", [a.replace("{t}", t) for a in w]))
    return out


SIZE_CASES = (
    ["generate", "--map", "huge.map"],
    ["mapd", "huge.map", "--pd", "warehouse.map.pd"],
    ["validate", "sparse.json"],
    ["generate", "--preset", "paper", "--lines", "1000000"],
    ["generate", "--preset", "paper", "--lines", "93500"],
    ["mapd", "warehouse.map", "--pd", "warehouse.map.pd", "--tasks", "2147483648"],
    ["mapd", "warehouse.map", "--pd", "warehouse.map.pd", "--agents", "1000000"],
    ["mapd", "warehouse.map", "--pd", "warehouse.map.pd", "--agents", "352", "--tasks", "5000",
     "--time-limit", "2"],
    ["channel", "trace", "-K", "1000000", "--slots", "100000000", "-o", "t.npz"],
    ["channel", "montecarlo", "-K", "100000", "--slots", "100000000"],
    ["simulate", "small.json", "--mrta", "greedy", "--map-horizon", "2147483648"],
    ["simulate", "small.json", "--mrta", "greedy", "--hold-slots", "99999999999999999999"],
    ["simulate", "small.json", "--mrta", "greedy", "--radius", "5000"],
    ["simulate", "small.json", "--slot-cap", "99999999999999999999"],
    ["simulate", "small.json", "--mrta", "greedy", "--time-limit", "1e-9"],
    ["generate", "--preset", "small", "--deadline-slack", "1e308"],
    ["generate", "--preset", "small", "--width", "5000"],
    ["channel", "repro", "--mc-slots", "2"],
    ["solve", "small.json", "--method", "cpsat", "--threads", "99999999999999999999"],
    ["sweep", "smoke", "--quick", "--db", "s.sqlite", "--no-report", "--workers", "1",
     "--lease", "1e308"],
    ["simulate", "small.json", "--select", "65"],
    ["validate", "deep.json"],
)  # fmt: skip


def size_cases(rng: np.random.Generator, n: int) -> list[Case]:
    return [Case("sizes", list(SIZE_CASES[i % len(SIZE_CASES)])) for i in range(n)]


ENV_ACTIONS = ("-1", "5", "7", "2**40", "1.7", "2.0", "'3'", "np.float32(2.0)", "None", "[1]",
               "True", "np.array([1])", "float('nan')", "-(2**63)", "object()")  # fmt: skip
ENV_OTHER = ("unknown-agent", "after-end", "list-actions", "radius-5000", "map-radius-1e6",
             "map-slots-1e6", "huge-observation", "after-end-empty")  # fmt: skip


def env_cases(rng: np.random.Generator, n: int) -> list[Case]:
    out = []
    for i in range(n):
        if i % 3 == 2:
            out.append(Case("env", ["other", ENV_OTHER[int(rng.integers(len(ENV_OTHER)))]]))
        else:
            agent = int(rng.integers(2))
            act = ENV_ACTIONS[int(rng.integers(len(ENV_ACTIONS)))]
            out.append(Case("env", ["action", f"{agent}:{act}"]))
    return out


DRAWS: dict[str, Callable[[np.random.Generator, int], list[Case]]] = {
    "flags": flag_cases,
    "files": file_cases,
    "plugins": plugin_cases,
    "stores": store_cases,
    "writers": writer_cases,
    "sizes": size_cases,
    "env": env_cases,
}


def draw_cases(seed: int, counts: dict[str, int]) -> list[Case]:
    """Every kind's cases, each kind from its own child generator of ``seed``."""
    gens = np.random.default_rng(seed).spawn(len(KINDS))
    return [c for k, g in zip(KINDS, gens, strict=True) for c in DRAWS[k](g, counts.get(k, 0))]


# ------------------------------------------------------------------------------ running
def _snapshot(folder: Path) -> dict[str, tuple[int, int, str]]:
    out = {}
    for p in sorted(folder.rglob("*")):
        st = os.lstat(p)
        digest = ""
        if stat.S_ISREG(st.st_mode):
            digest = hashlib.sha256(p.read_bytes()).hexdigest()
        out[str(p.relative_to(folder))] = (stat.S_IFMT(st.st_mode), stat.S_IMODE(st.st_mode),
                                           digest)  # fmt: skip
    return out


def _prepare(case: Case, work: Path, fixtures: Path) -> list[str]:
    shutil.copytree(fixtures, work, dirs_exist_ok=True)
    os.mkfifo(work / "pipe.json")
    (work / "ro").mkdir()
    argv = list(case.argv)
    if case.note.startswith("write:"):
        body = bytes.fromhex(case.note[6:].split("|", 1)[0])
        (work / "mutated.json").write_bytes(body)
        argv = [a.replace("{f}", "mutated.json") for a in argv]
    elif case.note.startswith("store:"):
        _, edit, seed = case.note.split(":")
        db = _edit_store(work, edit, int(seed))  # once: not once per argument
        argv = [a.replace("{s}", db) for a in argv]
    if case.kind == "sizes":
        (work / "huge.map").write_text("type octile\nheight 5000\nwidth 5000\nmap\n"
                                       + ("." * 5000 + "\n") * 3)  # fmt: skip
        with (work / "sparse.json").open("wb") as fh:
            fh.truncate(300 * 2**20)  # sparse: no disk, no memory
        (work / "deep.json").write_text("[" * 100_000 + "]" * 100_000)
    os.chmod(work / "ro", 0o555)
    return argv


def _edit_store(work: Path, edit: str, seed: int) -> str:
    rng = np.random.default_rng(seed)
    db = work / "store.sqlite"
    if edit == "readonly-dir":
        shutil.copyfile(db, work / "ro" / "store.sqlite")
        return "ro/store.sqlite"
    raw = bytearray(db.read_bytes())
    if edit == "flip":
        for _ in range(8):
            raw[int(rng.integers(100, len(raw)))] ^= 0xFF
        db.write_bytes(bytes(raw))
    elif edit == "truncate":
        db.write_bytes(bytes(raw[: int(rng.integers(1, len(raw)))]))
    elif edit == "empty":
        db.write_bytes(b"")
    elif edit == "text":
        db.write_text("not a store\n")
    elif edit == "foreign":
        db.unlink()
        with closing(sqlite3.connect(db)) as con, con:
            con.execute("create table runs (x)")
    elif edit.endswith("-rows"):
        value = {
            "nan-rows": "'{\"makespan\": NaN}'",
            "null-rows": "NULL",
            "abc-rows": '\'{"makespan": "abc"}\'',
            "inf-rows": "'{\"makespan\": 1e999}'",
        }
        # closed (checkpointed) before its side files go: ``with connect()`` only commits, and
        # unlinking the -wal of an open connection loses the edit (the next open: disk I/O error)
        with closing(sqlite3.connect(db)) as con, con:
            con.execute(f"update runs set metrics = {value[edit]} where rowid % 2 = 0")
        for side in ("-wal", "-shm"):
            (work / f"store.sqlite{side}").unlink(missing_ok=True)
    return "store.sqlite"


def run_case(case: Case, fixtures: Path, timeout: float) -> Outcome:
    work = Path(tempfile.mkdtemp(prefix="agvhostile-"))
    try:
        argv = _prepare(case, work, fixtures)
        before = _snapshot(work)
        env = {**os.environ, "MPLBACKEND": "Agg", "COLUMNS": "200"}
        env.pop("AGVBENCH_TRACEBACK", None)
        t0 = time.perf_counter()
        try:
            proc = subprocess.run([str(agvbench()), *argv], cwd=work, env=env, timeout=timeout,
                                  capture_output=True, text=True, errors="replace",
                                  start_new_session=True)  # fmt: skip
        except subprocess.TimeoutExpired:
            return Outcome(case, None, timeout, ["hang"])
        out = Outcome(case, proc.returncode, time.perf_counter() - t0)
        out.err_tail = proc.stderr.strip()[-400:]
        if "Traceback" in proc.stderr or "Traceback" in proc.stdout:
            out.failures.append("traceback")
        if proc.returncode not in (0, 1, 2):
            out.failures.append("exit70")
        out.failures += _damage(before, _snapshot(work), argv, proc.returncode)
        return out
    finally:
        os.chmod(work / "ro", 0o755) if (work / "ro").exists() else None
        shutil.rmtree(work, ignore_errors=True)


def _damage(
    before: dict[str, tuple[int, int, str]], after: dict[str, tuple[int, int, str]],
    argv: list[str], code: int,
) -> list[str]:  # fmt: skip
    """A fixture changed (by a failed command, or one the command was not asked to write),
    or a failed command left a new file."""
    named = set(argv)
    problems = []
    for path, old in before.items():
        new = after.get(path)
        if new == old:
            continue
        top = path.split("/", 1)[0]
        asked = path in named or top in named or any(a.startswith(top + "/") for a in named)
        if code == 0 and asked and new is not None and old[0] == new[0]:
            continue  # the command's own output, replaced as asked (a regular file still)
        problems.append(f"damaged:{path}")
    if code != 0:
        new_files = [p for p in after if p not in before]
        if new_files:
            problems.append(f"left:{new_files[0]}")
    return problems


ENV_SCRIPT = r"""
import json, sys
import numpy as np
from pydantic import ValidationError
from instances.generate import config_for, generate
from sim.config import SimConfig
from sim.marl import MarlConfig, parallel_env

CLEAR = (ValueError, TypeError, RuntimeError, ValidationError)
inst = generate(config_for("small", seed=1))

def env():
    e = parallel_env(inst, SimConfig(scheme="local", mrta="greedy", slot_cap=60))
    e.reset(seed=0)
    return e

def attempt(fn):
    try:
        fn()
    except CLEAR as e:
        return "refused", f"{type(e).__name__}: {str(e)[:200]}"
    except BaseException as e:
        return "unclear", f"{type(e).__name__}: {str(e)[:200]}"
    return "taken", ""

def _unknown():
    env().step({"agv_0": 0, "agv_99": 1})

def _finished():
    e = env()
    while e.agents:
        e.step({a: 0 for a in e.agents})
    return e

def _huge():
    big = generate(config_for("paper", agents=1000, seed=0))
    parallel_env(big, SimConfig(radius=64), MarlConfig(map_radius=64, map_slots=1024))

OTHER = {
    "unknown-agent": _unknown,
    "after-end": lambda: _finished().step({"agv_0": 1}),
    "after-end-empty": lambda: _finished().step({}),
    "list-actions": lambda: env().step([0, 1]),
    "radius-5000": lambda: SimConfig(radius=5000),
    "map-radius-1e6": lambda: MarlConfig(map_radius=10**6),
    "map-slots-1e6": lambda: MarlConfig(map_slots=10**6),
    "huge-observation": _huge,
}

def one(what, value):
    if what != "action":
        verdict, msg = attempt(OTHER[value])
        return {"ok": verdict == "refused", "verdict": verdict, "message": msg}
    agent, act = value.split(":", 1)
    e = env()
    pos = list(e.floor.pos)
    verdict, msg = attempt(lambda: e.step({f"agv_{agent}": eval(act)}))
    ok = verdict == "refused" and e.floor.pos == pos
    return {"ok": ok, "verdict": verdict, "message": msg}

for what, value in json.loads(sys.argv[1]):
    print(json.dumps(one(what, value)), flush=True)
"""


def run_env_cases(cases: list[Case], timeout: float) -> list[Outcome]:
    """Env cases in one process (its imports once); a hang or crash marks the whole batch."""
    t0 = time.perf_counter()
    try:
        batch = json.dumps([c.argv for c in cases])
        proc = subprocess.run(
            [sys.executable, "-c", ENV_SCRIPT, batch],
            cwd=ROOT, timeout=timeout * len(cases), capture_output=True, text=True,
        )  # fmt: skip
    except subprocess.TimeoutExpired:
        return [Outcome(c, None, timeout, ["hang"]) for c in cases]
    each = (time.perf_counter() - t0) / max(1, len(cases))
    lines = proc.stdout.strip().splitlines()
    out = []
    for i, c in enumerate(cases):
        o = Outcome(c, proc.returncode, each)
        try:
            res = json.loads(lines[i])
        except (json.JSONDecodeError, IndexError):
            o.failures.append("exit70")
            o.err_tail = proc.stderr[-400:]
            out.append(o)
            continue
        o.err_tail = f"{res['verdict']}: {res['message']}"
        if not res["ok"]:
            o.failures.append("traceback" if res["verdict"] == "unclear" else "accepted")
        out.append(o)
    return out


def _guarded(case: Case, fixtures: Path, timeout: float) -> Outcome:
    """:func:`run_case`; a fault of the harness itself is recorded, never the campaign's end."""
    try:
        return run_case(case, fixtures, timeout)
    except Exception as e:  # the campaign goes on, the case is reported
        return Outcome(case, None, 0.0, ["harness"], f"{type(e).__name__}: {e}")


def run_campaign(
    cases: list[Case], workers: int, timeout: float, log: Callable[[str], None] = print
) -> list[Outcome]:
    fixtures = Path(tempfile.mkdtemp(prefix="agvhostile-fixtures-"))
    try:
        build_fixtures(fixtures)
        env = [c for c in cases if c.kind == "env"]
        done: list[Outcome] = run_env_cases(env, timeout) if env else []
        cli = [c for c in cases if c.kind != "env"]
        with ThreadPoolExecutor(workers) as pool:
            for i, o in enumerate(pool.map(lambda c: _guarded(c, fixtures, timeout), cli)):
                done.append(o)
                if o.failures:
                    log(f"FAIL {o.case.kind} {o.failures} agvbench {' '.join(o.case.argv)[:300]}"
                        f" || {o.err_tail[-200:]}")  # fmt: skip
                if (i + 1) % 100 == 0:
                    bad = sum(bool(x.failures) for x in done)
                    log(f"{i + 1}/{len(cli)} command cases, {bad} failed so far")
        return done
    finally:
        shutil.rmtree(fixtures, ignore_errors=True)


def summary(outcomes: list[Outcome]) -> dict[str, Any]:
    by_kind: dict[str, Counter[str]] = {}
    for o in outcomes:
        c = by_kind.setdefault(o.case.kind, Counter())
        c["cases"] += 1
        c[f"exit {o.code}"] += 1
        for f in o.failures:
            c[f.split(":", 1)[0]] += 1
    totals: Counter[str] = Counter()
    for c in by_kind.values():
        totals.update(c)
    return {
        "cases": len(outcomes),
        "failed": sum(bool(o.failures) for o in outcomes),
        "totals": dict(totals),
        "by_kind": {k: dict(v) for k, v in by_kind.items()},
        "slowest_s": round(max((o.seconds for o in outcomes), default=0.0), 1),
    }


def _iter_failures(outcomes: list[Outcome]) -> Iterator[dict[str, Any]]:
    for o in outcomes:
        if o.failures:
            yield {**asdict(o.case), "code": o.code, "failures": o.failures, "err": o.err_tail}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=28)
    ap.add_argument("--scale", type=float, default=1.0, help="multiply every kind's count")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=60.0)
    ap.add_argument("--kinds", default=",".join(KINDS))
    ap.add_argument("--json", type=Path, help="write the summary and the failures here")
    args = ap.parse_args(argv)
    kinds = args.kinds.split(",")
    counts = {k: max(1, round(DEFAULT_COUNTS[k] * args.scale)) for k in kinds}
    cases = draw_cases(args.seed, counts)
    print(f"{len(cases)} cases: {counts}", flush=True)
    t0 = time.perf_counter()
    shipped = _snapshot(SETS)
    outcomes = run_campaign(cases, args.workers, args.timeout, lambda s: print(s, flush=True))
    doc = {**summary(outcomes), "wall_s": round(time.perf_counter() - t0, 1),
           "seed": args.seed, "failures": list(_iter_failures(outcomes))}  # fmt: skip
    changed = [p for p, v in _snapshot(SETS).items() if shipped.get(p) != v]
    if changed:  # no case may touch the repository's own sets
        doc["failed"] += 1
        doc["failures"].append({"kind": "shipped sets", "changed": changed[:20]})
    print(json.dumps({k: v for k, v in doc.items() if k != "failures"}, indent=1))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(doc, indent=1) + "\n")
    return 1 if doc["failed"] else 0


if __name__ == "__main__":
    raise SystemExit(main())
