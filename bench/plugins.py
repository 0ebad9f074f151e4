"""A plugin's fault is the plugin's: user code (a solver, an assigner, a scheme, a channel
model) is called through :func:`call` and what it returns is checked by :func:`expect`, so an
exception it raises (``sys.exit`` and other ``BaseException`` too, but a real Ctrl-C or SIGTERM:
:func:`plugin_fault`) or a value of the wrong type is one :class:`PluginError` naming the plugin
and what it returned (exit 2), never an internal error of agvbench further down."""

from __future__ import annotations

import inspect
import signal
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from instances.errors import InputError

T = TypeVar("T")


class PluginError(InputError):
    """User code raised, or returned what its protocol does not allow."""


class Interrupted(KeyboardInterrupt):
    """A real Ctrl-C: what the agvbench program's SIGINT handler raises (:func:`on_signals`)."""


class Terminated(SystemExit):
    """A real SIGTERM: the agvbench program's handler unwinds with exit 128 + 15."""


def _interrupted(signum: int, frame: Any) -> None:
    raise Interrupted


def _terminated(signum: int, frame: Any) -> None:
    raise Terminated(128 + signum)


def on_signals() -> None:
    """SIGTERM unwinds as :class:`Terminated` (``finally`` blocks run: temporary files
    removed, a sweep's pool shut down, instead of the process vanishing mid-write) and
    SIGINT as :class:`Interrupted` (unless ignored), so a plugin's own ``sys.exit`` or
    ``raise KeyboardInterrupt`` is told from a real signal. Main thread only."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        return
    signal.signal(signal.SIGTERM, _terminated)
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        signal.signal(signal.SIGINT, _interrupted)


def plugin_fault(exc: BaseException) -> bool:
    """Whether ``exc``, raised while user code ran, is that code's fault: anything but an
    :class:`InputError` (the user's input, passed on), a real signal (:class:`Interrupted`,
    :class:`Terminated`), or a KeyboardInterrupt where it cannot be told from a real Ctrl-C
    (Python's own SIGINT handler, or another Python handler: a library caller). Where SIGINT
    is ignored or has the C default, no Ctrl-C raises: a KeyboardInterrupt is code's."""
    if isinstance(exc, InputError | Interrupted | Terminated):
        return False
    if isinstance(exc, KeyboardInterrupt):
        return signal.getsignal(signal.SIGINT) in (_interrupted, signal.SIG_IGN, signal.SIG_DFL)
    return True


def raised(exc: BaseException) -> str:
    """``raised KeyError: boom`` (the message's first line), ``raised SystemExit: 3``."""
    first = (str(exc).splitlines() or [""])[0][:200]
    return f"raised {type(exc).__name__}" + (f": {first}" if first else "")


def describe(value: Any) -> str:
    """A short picture of ``value`` for an error line: ``42 (int)``, ``None``."""
    if value is None:
        return "None"
    try:
        text = repr(value)
    except BaseException as e:  # the plugin's object: its __repr__ is user code too
        if not plugin_fault(e):
            raise
        text = f"<an object whose repr() {raised(e)}>"
    text = text if len(text) <= 60 else text[:57] + "..."
    return f"{text} ({type(value).__name__})"


PROJECT = Path(__file__).resolve().parents[1]
PACKAGES = ("instances", "models", "heuristics", "sim", "bench")


def _where(exc: BaseException) -> str:
    """The innermost frame of the plugin's own code (``file:line``), else ''."""
    for fr in reversed(traceback.extract_tb(exc.__traceback__)):
        path = Path(fr.filename)
        ours = any(path.is_relative_to(PROJECT / p) for p in PACKAGES)
        if path.suffix == ".py" and "site-packages" not in path.parts and not ours:
            return f" (in {path}:{fr.lineno})"
    return ""


def call(name: str, what: str, fn: Callable[..., T], *args: Any, field: str = "method") -> T:
    """``fn(*args)``; what it raises, if :func:`plugin_fault`, becomes a :class:`PluginError`
    naming ``name`` (the plugin) and ``what`` it was asked to do."""
    try:
        return fn(*args)
    except BaseException as e:
        if not plugin_fault(e):
            raise
        raise PluginError(f"plugin {name!r}: {what} {raised(e)}{_where(e)}", field=field) from e


def expect(
    name: str, what: str, value: Any, kind: type | tuple[type, ...], want: str, field: str
) -> Any:
    """``value`` if it is a ``kind``; else a :class:`PluginError` saying what came back."""
    if not isinstance(value, kind):
        raise PluginError(
            f"plugin {name!r}: {what} returned {describe(value)}, not {want}", field=field
        )
    return value


def has_methods(value: Any, *methods: str) -> bool:
    """Whether ``value`` has every one of ``methods`` as a callable (not a class)."""
    return not inspect.isclass(value) and all(callable(getattr(value, m, None)) for m in methods)
