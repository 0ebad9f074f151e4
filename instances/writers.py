"""Writers that lose nothing: every file agvbench writes goes through here.

A target is written as a temporary file in its own directory (``.NAME.XXXX.tmp``), flushed
and fsynced, then renamed over the target, so a kill mid-write leaves the old file whole; the
temporary file is removed on every exit path (an exception, Ctrl-C, SIGTERM through Python's
handlers). The new file gets the user's umask (or the mode of the file it replaces), not
``mkstemp``'s 0600. :func:`refuse_target` refuses, before any work, a target that is not a
regular file (a directory, FIFO, device or socket: renaming over ``/dev/null`` would replace
it) or that is one of the command's own inputs.

``generate-set --check`` reports leftover temporary files (:func:`stray_temp_files`).
"""

from __future__ import annotations

import os
import shutil
import stat
import tempfile
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

from instances.errors import InputError

PathLike = str | os.PathLike[str]
TEMP_SUFFIX = ".tmp"


def _umask() -> int:
    old = os.umask(0o022)
    os.umask(old)
    return old


def _mode_for(target: Path) -> int:
    try:
        st = target.stat()
    except OSError:
        return 0o666 & ~_umask()
    return stat.S_IMODE(st.st_mode) if stat.S_ISREG(st.st_mode) else 0o666 & ~_umask()


def temp_name(target: Path) -> str:
    """The prefix of ``target``'s temporary files (hidden, beside it)."""
    return f".{target.name}."


@contextmanager
def atomic_path(path: PathLike) -> Iterator[Path]:
    """A temporary path beside ``path`` to write by name (``savefig``, ``np.savez``, PIL);
    on a clean exit it is fsynced and renamed over ``path``, on any other it is removed."""
    target = Path(path)
    refuse_special(target, None)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(prefix=temp_name(target), suffix=TEMP_SUFFIX, dir=target.parent)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, _mode_for(target))
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    finally:
        tmp.unlink(missing_ok=True)


@contextmanager
def atomic_dir(path: PathLike) -> Iterator[Path]:
    """A temporary directory beside ``path`` to fill (a site of many files); on a clean exit
    its files move into ``path`` (the whole directory is renamed when ``path`` is new), on
    any other exit it is removed with the parent directories it created: a failed command
    leaves nothing behind."""
    target = Path(path)
    made = _missing_parents(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=temp_name(target), suffix=TEMP_SUFFIX, dir=target.parent))
    done = False
    try:
        yield tmp
        os.chmod(tmp, 0o777 & ~_umask())
        if target.exists():
            _merge_into(tmp, target)
        else:
            os.replace(tmp, target)
        done = True
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
        if not done:
            for d in made:  # deepest first
                try:
                    d.rmdir()
                except OSError:
                    break


def _missing_parents(target: Path) -> list[Path]:
    out, p = [], target.parent
    while not p.exists() and p != p.parent:
        out.append(p)
        p = p.parent
    return out


def _merge_into(src: Path, dst: Path) -> None:
    """Move every file of ``src`` to the same place under ``dst`` (each one a rename)."""
    for folder, _dirs, files in os.walk(src):
        rel = Path(folder).relative_to(src)
        (dst / rel).mkdir(parents=True, exist_ok=True)
        for f in files:
            os.replace(Path(folder) / f, dst / rel / f)


def write_atomic(path: PathLike, data: str | bytes) -> None:
    """Write ``data`` (text as UTF-8 with ``\\n`` line ends) to ``path`` atomically."""
    raw = data.encode("utf-8") if isinstance(data, str) else data
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        fh.write(raw)


def refuse_special(target: Path, flag: str | None) -> None:
    """A target that exists and is not a regular file is refused (a rename would replace a
    FIFO, a device such as /dev/null, or a socket)."""
    try:
        mode = os.stat(target).st_mode
    except (FileNotFoundError, NotADirectoryError):
        return
    except OSError as e:
        raise InputError(f"{target}: {e.strerror}", field=flag) from None
    if stat.S_ISREG(mode):
        return
    kind = (
        "a directory"
        if stat.S_ISDIR(mode)
        else "a FIFO"
        if stat.S_ISFIFO(mode)
        else "a device"
        if stat.S_ISCHR(mode) or stat.S_ISBLK(mode)
        else "a socket"
        if stat.S_ISSOCK(mode)
        else "not a regular file"
    )
    raise InputError(f"{target} is {kind}; agvbench writes regular files only", field=flag)


def refuse_target(target: Path, flag: str, inputs: Iterable[PathLike] = ()) -> None:
    """Before any work: ``target`` must be writable as a regular file and none of the
    command's ``inputs`` (compared by inode, so ``./x`` and a link to it count)."""
    refuse_special(target, flag)
    for src in inputs:
        try:
            same = os.path.samefile(src, target)
        except OSError:  # one of them does not exist (yet)
            same = False
        if same:
            raise InputError(
                f"{target} is the command's own input {src}; write to another file", field=flag
            )


def stray_temp_files(folder: Path) -> list[Path]:
    """Temporary files a killed writer left in ``folder`` (hidden ``.NAME.XXXX.tmp``)."""
    if not folder.is_dir():
        return []
    return sorted(p for p in folder.iterdir() if p.name.startswith(".") and p.suffix == ".tmp")
