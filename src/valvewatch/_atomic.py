"""Writing output files and folders atomically: a temporary beside the target, then a rename.

Whatever stops a write (an error, a full disk, Ctrl-C, SIGTERM turned into
:class:`KeyboardInterrupt` by the command line), the target is either the old
file or the new one, and no temporary is left behind. Errors of the operating
system become one :class:`~valvewatch._errors.OutputError` line naming the target.
"""

from __future__ import annotations

import os
import shutil
import stat
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from ._errors import OutputError, output_error

__all__ = ["atomic_dir", "atomic_path", "check_writable_target"]

#: Longest part of the target's name kept in a temporary's name (names are at most 255 bytes).
_NAME_KEEP = 200


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _default_mode() -> int:
    return 0o666 & ~_umask()


def _parent(p: Path) -> Path:
    return p.parent if str(p.parent) else Path(".")


def check_writable_target(path: str | os.PathLike[str], *, folder: bool = False) -> None:
    """Refuse a target that a rename must not replace: a device, a FIFO, a socket ...

    Raises
    ------
    OutputError
        If ``path`` exists and is neither a regular file (nor, with ``folder``, a
        folder), or cannot even be looked at (a name too long, for example).
    """
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return
    except OSError as exc:
        raise output_error(path, exc) from None
    if stat.S_ISREG(st.st_mode) or (folder and stat.S_ISDIR(st.st_mode)):
        return
    what = "a folder" if stat.S_ISDIR(st.st_mode) else "not a regular file"
    raise OutputError(f"{os.fspath(path)}: is {what}; give the name of a file to write")


def _temp_name(p: Path) -> str:
    return f".{p.name[:_NAME_KEEP]}."


@contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[str]:
    """Yield a temporary path beside ``path``; on success it replaces ``path``.

    The temporary file is created private (mode 0600); the published file gets the
    mode that ``open`` would have given it under the current umask. On any error the
    temporary file is removed and ``path`` is left as it was.

    Raises
    ------
    OutputError
        If the operating system refuses the write (read-only file system, disk full,
        name too long, missing folder, permission), or ``path`` is not a regular file.
    """
    p = Path(path)
    check_writable_target(p)
    tmp: str | None = None
    try:
        fd, tmp = tempfile.mkstemp(prefix=_temp_name(p), suffix=".tmp", dir=_parent(p))
        os.close(fd)
        yield tmp
        os.chmod(tmp, _default_mode())
        os.replace(tmp, p)
    except BaseException as exc:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
        if isinstance(exc, OSError) and not isinstance(exc, OutputError):
            raise output_error(p, exc) from None
        raise


@contextmanager
def atomic_dir(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary folder beside ``path``; on success its files land in ``path``.

    When ``path`` does not exist (or is empty) the temporary folder is renamed to it,
    so the folder appears whole; otherwise each file replaces its namesake in
    ``path`` by a rename. On any error, or an interruption, the temporary folder is
    removed and ``path`` is left as it was, so a later run is never blocked by a
    half-written folder.

    Raises
    ------
    OutputError
        If the operating system refuses to create or fill the folder.
    """
    p = Path(path)
    check_writable_target(p, folder=True)
    try:
        tmp = Path(tempfile.mkdtemp(prefix=_temp_name(p), suffix=".tmp", dir=_parent(p)))
    except OSError as exc:
        raise output_error(p, exc) from None
    try:
        yield tmp
        os.chmod(tmp, 0o777 & ~_umask())
        _publish_dir(tmp, p)
    except BaseException as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        if isinstance(exc, OutputError):  # name the file as it would have been published
            err = OutputError(str(exc).replace(str(tmp), str(p)))
            err.errno = exc.errno
            raise err from None
        if isinstance(exc, OSError):
            raise output_error(p, exc) from None
        raise


def _publish_dir(tmp: Path, p: Path) -> None:
    if not p.is_dir():
        os.rename(tmp, p)
        return
    try:
        os.rmdir(p)  # only succeeds when empty
    except OSError:
        pass
    else:
        os.rename(tmp, p)
        return
    for f in sorted(tmp.iterdir()):
        os.replace(f, p / f.name)
    tmp.rmdir()
