"""Fuzz every ``agvbench`` command with arguments drawn from their declared types plus hostile
values (huge, negative, NaN, inf, empty, directories, missing parents, wrong extensions):
never a traceback, exit code 0, 1 or 2, and each case within a time budget.

Commands whose default work takes minutes (``demo``, ``table *``, ``channel repro``, ``mapd``,
``references``) and ``generate-set`` (it rewrites the shipped sets) are not drawn here; the
writers of the first ones are checked before any work in ``test_cli_robustness.py``.
"""

from __future__ import annotations

import enum
import os
import stat
import tempfile
import typing
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.bench.conftest import SETS, Hang, budget

CASE_BUDGET_S = 120  # a hang detector: the slowest valid case takes ~2 s, but a first call with new
# argument types makes numba compile SA kernels (~13-20 s on a loaded 2-core machine)
# Minutes of default work (``demo``, ``table``, ``channel repro``, ``mapd``, ``references``,
# ``site``: every shipped set's pages and Gantt charts), or writing into the shipped sets
# (``generate-set``): left out, see the module docstring.
LONG_RUNNING = {
    ("demo",),
    ("channel", "repro"),
    ("table",),
    ("mapd",),
    ("references",),
    ("generate-set",),
    ("site",),  # builds the site of every shipped set: minutes (issue 27 tests it on its own)
}

HUGE_INTS = [
    "0",
    "-1",
    "-7",
    "2147483648",
    "1000000000000",
    "99999999999999999999",
    "9223372036854775808",
]
HOSTILE_FLOATS = ["nan", "inf", "-inf", "-1", "0", "1e308", "-0.0", "1e-320", "1e999"]
HOSTILE_TEXT = [
    "",
    " ",
    "0",
    "-1",
    "nan",
    "inf",
    "99999999999999999999",
    "1:10000000",
    "5:1",
    "1,,2",
    "C=99999999999999999999",
    "C=1000000,S=2",
    "C=60,downlink=uplink-ok",
    "bogus",
    "x=1,=",
]


def _commands() -> list[tuple[tuple[str, ...], Any]]:
    """``(path, command)`` for every leaf command of the typer app (its own click: duck-typed)."""
    from bench.cli import command

    out: list[tuple[tuple[str, ...], Any]] = []

    def walk(cmd: Any, path: tuple[str, ...]) -> None:
        if any(path[: len(p)] == p for p in LONG_RUNNING):
            return
        if hasattr(cmd, "commands"):
            for name, sub in cmd.commands.items():
                walk(sub, (*path, name))
        else:
            out.append((path, cmd))

    walk(command().load_all(), ())
    return out


def _annotation(param: Any) -> Any:
    """The declared type, ``X`` of ``X | None``."""
    ann = param.type_descriptor.annotation
    args = [a for a in typing.get_args(ann) if a is not type(None)]
    return args[0] if len(args) == 1 else ann


COMMANDS = _commands()


def _paths(root: Path) -> dict[str, Path]:
    """Files and folders a path argument is drawn from (made once per test)."""
    small = root / "small.json"  # a copy: a drawn writer may overwrite it, never the shipped set
    small.write_bytes((SETS / "small" / "small-s0-k2-m4.json").read_bytes())
    plan = root / "plan.json"
    plan.write_text('{"format": "agvbench-plan", "version": 1, "sequences": [[0, 1], [2, 3]]}')
    empty = root / "empty.json"
    empty.write_text("")
    text = root / "notes.txt"
    text.write_text("hello\n")
    (root / "adir").mkdir()
    os.mkfifo(root / "pipe.json")  # a stand-in for /dev/null and friends: read or written, refused
    return {
        "small": small,
        "plan": plan,
        "empty": empty,
        "text": text,
        "dir": root / "adir",
        "missing": root / "missing" / "deeper" / "x.json",
        "missing-png": root / "nope" / "x.png",
        "new-json": root / "out.json",
        "new-png": root / "out.png",
        "new-gif": root / "out.gif",
        "new-csv": root / "out.csv",
        "new-txt": root / "out.txt",
        "new-sqlite": root / "new.sqlite",
        "long-name": root / ("n" * 300 + ".json"),
        "fifo": root / "pipe.json",
    }


def _value(param: Any, paths: dict[str, Path]) -> st.SearchStrategy[str]:
    t = _annotation(param)
    name = (param.name or "").lower()
    path_values = st.sampled_from([str(p) for p in paths.values()] + [""])
    if param.param_type_name == "argument" and name in ("plan", "instance", "file"):
        usual = paths["plan"] if name == "plan" else paths["small"]
        return st.one_of(st.just(str(usual)), st.just(str(usual)), path_values)  # mostly valid
    if t is Path:
        return path_values
    if isinstance(t, type) and issubclass(t, enum.Enum):
        return st.sampled_from([*(str(m.value) for m in t), "bogus", ""])
    if t is int:
        return st.one_of(st.integers(-3, 120).map(str), st.sampled_from(HUGE_INTS))
    if t is float:
        return st.one_of(
            st.floats(-5, 500, allow_nan=False).map(lambda f: f"{f:.3g}"),
            st.sampled_from(HOSTILE_FLOATS),
        )
    if any(w in name for w in ("file", "path", "instance", "plan", "trace")):
        return path_values
    return st.one_of(
        st.sampled_from(HOSTILE_TEXT), st.text(alphabet="0123456789:,=.-CSDKabx", max_size=12)
    )


@st.composite
def invocations(draw: st.DrawFn, paths: dict[str, Path]) -> list[str]:
    path, cmd = draw(st.sampled_from(COMMANDS))
    argv = list(path)
    options = [p for p in cmd.params if p.param_type_name == "option" and p.name != "help"]
    for p in cmd.params:
        if p.param_type_name == "argument" and (p.required or draw(st.booleans())):
            argv.append(draw(_value(p, paths)))
    chosen = draw(st.lists(st.sampled_from(options), max_size=4, unique_by=id)) if options else []
    for p in chosen:
        flag = max(p.opts, key=len)
        if p.is_flag:
            argv.append(flag)
        else:
            argv += [flag, draw(_value(p, paths))]
    return argv


@pytest.mark.filterwarnings("ignore")
def test_every_command_survives_hostile_arguments(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from bench.cli import main

    root = Path(tempfile.mkdtemp(prefix="agvfuzz-"))
    paths = _paths(root)
    monkeypatch.chdir(root)  # default outputs (results/...) land in the scratch folder
    monkeypatch.setenv("MPLBACKEND", "Agg")
    seen: list[list[str]] = []
    # numba compiles the SA/LNS kernels on their first call in a process (13-20 s on a
    # loaded 2-core machine, then cached on disk): compile them outside the per-case budget,
    # which an interrupted compilation would also leave broken for the rest of the process
    # (the first SA call compiles all of them, so 5 iterations do: the full tiny solve of
    # this 4-task instance is ~2.4 s of CPU spent on nothing the fuzz checks)
    for warm in (
        ["simulate", str(paths["small"])],
        ["solve", str(paths["small"]), "--method", "sa", "--param", "iterations=5"],
    ):
        assert main(warm) == 0

    @settings(
        max_examples=int(os.environ.get("AGVBENCH_FUZZ_EXAMPLES", "60")),
        deadline=None,
        derandomize=True,
        suppress_health_check=list(HealthCheck),
        database=None,
    )
    @given(invocations(paths))
    def case(argv: list[str]) -> None:
        seen.append(argv)
        capsys.readouterr()
        try:
            with budget(CASE_BUDGET_S):
                code = main(argv)
        except Hang:
            pytest.fail(f"agvbench {' '.join(argv)}: no answer within {CASE_BUDGET_S} s")
        cap = capsys.readouterr()
        where = f"agvbench {' '.join(argv)}"
        if os.environ.get("AGVBENCH_FUZZ_LOG"):
            with open(os.environ["AGVBENCH_FUZZ_LOG"], "a") as f:
                f.write(f"{code} {where} || {cap.err.strip().splitlines()[-1:]}\n")
        assert code in (0, 1, 2), (where, code, cap.err[-2000:])
        assert "Traceback" not in cap.err and "Traceback" not in cap.out, (where, cap.err[-3000:])
        if code == 2:
            assert cap.err.strip(), where
        assert not (root / "missing").exists() and not (root / "nope").exists(), where
        assert stat.S_ISFIFO(os.stat(root / "pipe.json").st_mode), where  # never replaced

    case()
    reached = {p for p, _ in COMMANDS for a in seen if tuple(a[: len(p)]) == p}
    assert 2 * len(reached) >= len(COMMANDS), sorted(reached)  # the draws cover the CLI
