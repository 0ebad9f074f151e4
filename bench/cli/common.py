"""Shared CLI plumbing: one-line errors with exit code 2, JSON output, rich console."""

from __future__ import annotations

import functools
import json
import os
import re
import sys
import sysconfig
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn, ParamSpec, TypeVar

import typer
from pydantic import ValidationError

try:  # typer >= 0.20 vendors click
    from typer._click import exceptions as click_exc
except ImportError:  # pragma: no cover
    from click import exceptions as click_exc  # type: ignore[no-redef]

from bench.config_file import one_line
from bench.experiments.keys import jsonable
from bench.experiments.progress import is_terminal
from bench.plugins import Terminated, on_signals
from instances.errors import InfeasiblePlanError, InputError
from instances.writers import refuse_target

P = ParamSpec("P")
R = TypeVar("R")

if TYPE_CHECKING:
    from rich.console import Console


PIPE_WIDTH = 1000  # columns of a table written to a pipe or file: its natural width


class LazyConsole:
    """A rich Console made on first use: importing rich costs 0.1 s of CPU that ``validate``
    and ``version`` do not need."""

    def __init__(self, stderr: bool) -> None:
        self._stderr = stderr
        self._console: Console | None = None

    def get(self) -> Console:
        if self._console is None:
            from rich.console import Console

            stream = sys.stderr if self._stderr else sys.stdout
            # a pipe or file has no width: rich would cut tables to 80 columns
            wide = not is_terminal(stream) and "COLUMNS" not in os.environ
            self._console = Console(stderr=self._stderr, width=PIPE_WIDTH if wide else None)
        return self._console

    def __getattr__(self, name: str) -> Any:
        return getattr(self.get(), name)


console = LazyConsole(stderr=False)
err_console = LazyConsole(stderr=True)


def pydantic_one_line(exc: ValidationError, source: str | None = None) -> str:
    """First error of a pydantic ValidationError as ``source: field.path: message``."""
    return one_line(exc, source)


def one_line_errors(fn: Callable[P, R]) -> Callable[P, R]:
    """Turn bad input into one stderr line + exit 2 inside the command itself, so a command
    behaves the same when invoked without :func:`run_guarded` (e.g. by typer's test runner)."""

    @functools.wraps(fn)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
        try:
            return fn(*args, **kwargs)
        except InputError as e:
            fail(e.one_line())
        except InfeasiblePlanError as e:
            fail(str(e))
        except ValidationError as e:
            fail(pydantic_one_line(e))
        raise AssertionError("unreachable")

    return wrapper


def fail(message: str, code: int = 2) -> NoReturn:
    """Print one line on stderr and exit."""
    print(f"error: {message}", file=sys.stderr)
    raise SystemExit(code)


def terminate_as_exit() -> None:
    """SIGTERM raises SystemExit(143) in the main thread: ``finally`` blocks run (temporary
    files removed, a sweep's pool shut down) instead of the process vanishing mid-write; a
    real SIGTERM or Ctrl-C is told from a plugin's own exit (:func:`bench.plugins.on_signals`)."""
    on_signals()


def run_guarded(fn: Callable[[], Any]) -> int:
    try:
        result = fn()
    except SystemExit as e:  # typer.Exit and our fail(); a plugin's sys.exit is its fault
        if not isinstance(e, Terminated) and not crash_line(e)[1]:
            return _internal(e)
        return int(e.code or 0) if isinstance(e.code, int) or e.code is None else 2
    except typer.Exit as e:
        return int(e.exit_code)
    except typer.Abort:
        print("error: aborted", file=sys.stderr)
        return 130
    except click_exc.NoArgsIsHelpError as e:
        e.show()
        return 0
    except click_exc.UsageError as e:
        print(f"error: {e.format_message()}", file=sys.stderr)
        return 2
    except click_exc.ClickException as e:
        print(f"error: {e.format_message()}", file=sys.stderr)
        return 2
    except InputError as e:
        print(f"error: {e.one_line()}", file=sys.stderr)
        return 2
    except InfeasiblePlanError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except ValidationError as e:
        print(f"error: {pydantic_one_line(e)}", file=sys.stderr)
        return 2
    except OSError as e:  # a path the user gave: too long, a loop of links, no room, ...
        if e.filename is None:
            return _internal(e)
        print(f"error: {e.filename}: {e.strerror}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except BaseException as e:  # a bug: a plugin's (exit 2, its input) or ours (exit 70)
        return _internal(e)
    return int(result) if isinstance(result, int) else 0


def _internal(e: BaseException) -> int:
    if os.environ.get("AGVBENCH_TRACEBACK"):
        raise e
    line, ours = crash_line(e)
    print(f"error: {line}", file=sys.stderr)
    return INTERNAL_ERROR if ours else 2


INTERNAL_ERROR = 70  # EX_SOFTWARE: never a valid outcome, so the CLI fuzz test catches it
PROJECT = Path(__file__).resolve().parents[2]
PACKAGES = ("instances", "models", "heuristics", "sim", "bench")
STDLIB = Path(sysconfig.get_paths()["stdlib"]).resolve()


def crash_line(exc: BaseException) -> tuple[str, bool]:
    """One line for an unexpected exception, naming the file that raised it, and whether that
    was the project's own code or a plugin's: the innermost frame outside the installed
    libraries and the standard library decides."""
    files = []
    tb = exc.__traceback__
    while tb is not None:
        files.append(Path(tb.tb_frame.f_code.co_filename).resolve())
        tb = tb.tb_next
    code = [f for f in files if not _is_library(f)]
    what = f"{type(exc).__name__}: {exc}"
    hint = "AGVBENCH_TRACEBACK=1 shows the traceback"
    if code and not _is_ours(code[-1]):
        return f"a plugin raised {what} (in {code[-1]}); {hint}", False
    at = f" (in {code[-1].relative_to(PROJECT)})" if code else ""
    return f"internal error, please report it: {what}{at}; {hint}", True


def _is_library(path: Path) -> bool:
    """Installed libraries, the standard library, and frames without a Python source file
    of their own (``numpy/random/_common.pyx``, ``<frozen importlib._bootstrap>``)."""
    return (
        "site-packages" in path.parts
        or path.is_relative_to(STDLIB)
        or path.suffix != ".py"
        or not path.is_file()
    )


def _is_ours(path: Path) -> bool:
    try:
        rel = path.relative_to(PROJECT)
    except ValueError:
        return False
    return rel.parts[0] in PACKAGES if rel.parts else False


def emit_json(obj: Any) -> None:
    """Print ``obj`` as one JSON document on stdout."""
    print(json.dumps(obj, default=jsonable))


def wrote(path: Path | str, what: str = "") -> None:
    """Name a file the command wrote, on stderr (stdout stays the result, e.g. ``--json``)."""
    print(f"wrote {path}" + (f" ({what})" if what else ""), file=sys.stderr, flush=True)


def parse_names(text: str, flag: str) -> list[str]:
    """``"a,b, c"`` -> ``["a", "b", "c"]``: stripped, empties dropped, at least one."""
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise InputError(f"expected NAME or NAME1,NAME2; got {text!r}", field=flag)
    return names


MAX_LIST_VALUES = 10_000  # values of one list flag: a table of more is not read by anyone


def parse_int_list(text: str, flag: str, lo: int = 1, hi: int = 2**63 - 1) -> list[int]:
    """``"5"``, ``"1:10"``, ``"10:100:10"``, ``"2,5,10"`` (mixable: ``"1:4,8"``) -> ints in
    ``lo..hi`` (int64 at most: a seed or a count past it would overflow later, after work)."""
    out: list[int] = []
    for part in (p.strip() for p in text.split(",")):
        m = re.fullmatch(r"([0-9]+)(?::([0-9]+)(?::([0-9]+))?)?", part)
        if not m:
            raise InputError(f"expected K, A:B, A:B:STEP or K1,K2; got {text!r}", field=flag)
        a = int(m.group(1))
        b = int(m.group(2)) if m.group(2) else a
        step = int(m.group(3)) if m.group(3) else 1
        if step < 1 or b < a:
            raise InputError(f"empty or backwards range {part!r}", field=flag)
        if len(out) + (b - a) // step + 1 > MAX_LIST_VALUES:
            raise InputError(f"more than {MAX_LIST_VALUES:,} values in {text!r}", field=flag)
        out.extend(range(a, b + 1, step))
    if min(out) < lo:
        raise InputError(f"values must be >= {lo}, got {min(out)}", field=flag)
    if max(out) > hi:
        raise InputError(f"values must be <= {hi:,}, got {max(out)}", field=flag)
    return list(dict.fromkeys(out))


PLOT_SUFFIXES = (".png", ".pdf", ".svg")  # what matplotlib's savefig writes by extension


def check_output(
    path: Path | None,
    flag: str,
    suffixes: tuple[str, ...] = (),
    *,
    directory: bool = False,
    make_parents: bool = False,
    inputs: tuple[Path | str, ...] = (),
    kind: str | None = None,
) -> None:
    """Refuse, before any work, an output the command could not write where it was asked:
    a file path that is a directory or lacks one of ``suffixes`` (matplotlib would add
    ``.png`` to a directory's name, or fail on ``.txt`` after the whole run), a directory path
    that is an existing file, or a parent that is missing (created only when ``make_parents``:
    the default locations under ``results/``), not a directory or not writable; a FIFO or
    a device (a rename would replace it), one of the command's ``inputs``, or an agvbench
    file of another format than ``kind``."""
    if path is None:
        return
    _check_name_length(path, flag)
    if directory:
        if path.exists() and not path.is_dir():
            raise InputError(f"{path} exists and is not a directory", field=flag)
    elif path.is_dir():
        want = f" ending in {' or '.join(suffixes)}" if suffixes else ""
        raise InputError(f"{path} is a directory; give a file name{want}", field=flag)
    elif suffixes and path.suffix.lower() not in suffixes:
        raise InputError(f"{path.name} must end in {' or '.join(suffixes)}", field=flag)
    else:
        refuse_target(path, flag, inputs)  # a FIFO, a device, the command's own input
        _refuse_other_kind(path, flag, kind)
    _check_parent(path.parent, flag, make_parents)


_FORMAT = re.compile(rb'"format"\s*:\s*"(agvbench-[a-z-]+)"')


def _refuse_other_kind(path: Path, flag: str, kind: str | None) -> None:
    """A writer of agvbench ``kind`` files does not replace another kind of agvbench file
    (``generate -o plan.json`` would silently lose the plan)."""
    if kind is None or not path.is_file():
        return
    try:
        with path.open("rb") as fh:
            head = fh.read(4096)
    except OSError:
        return
    m = _FORMAT.search(head)
    if m and m.group(1).decode() != kind:
        raise InputError(
            f"{path} is an {m.group(1).decode()} file; not replaced by an {kind} file "
            "(remove it first or write elsewhere)",
            field=flag,
        )


def _check_name_length(path: Path, flag: str) -> None:
    """A file name past the file system's limit (ENAMETOOLONG at the write, after the work)."""
    try:
        name_max = os.pathconf(path.parent if str(path.parent) else ".", "PC_NAME_MAX")
    except (OSError, ValueError):
        name_max = 255
    longest = max((len(p.encode(errors="surrogateescape")) for p in path.parts), default=0)
    if longest > name_max:
        raise InputError(f"a file name longer than {name_max} bytes ({longest})", field=flag)
    if len(str(path.absolute()).encode(errors="surrogateescape")) >= 4096:
        raise InputError("path longer than 4096 bytes", field=flag)


def _check_parent(parent: Path, flag: str, make_parents: bool) -> None:
    existing = parent
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if existing != parent and not make_parents:
        raise InputError(f"directory {parent} does not exist", field=flag)
    if not existing.is_dir():
        raise InputError(f"{existing} is not a directory", field=flag)
    if not os.access(existing, os.W_OK | os.X_OK):
        raise InputError(f"directory {existing} is not writable", field=flag)
