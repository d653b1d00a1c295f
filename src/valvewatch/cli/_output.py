"""Output files and progress: refusing to overwrite a file unasked, context on stderr."""

from __future__ import annotations

import argparse
import os
import stat
import sys
from pathlib import Path

from .._errors import DataError, OutputError, output_error


def check_output_path(path: str, *, force: bool, inputs: tuple[str, ...] = ()) -> Path:
    """Refuse to overwrite an existing file unless ``--force``, and never an input file.

    A target that is not a regular file (a device node, a FIFO, a socket) is
    refused even with ``--force``: publishing the output would replace it.
    """
    p = Path(path)
    try:
        st: os.stat_result | None = os.stat(p)
    except FileNotFoundError:
        st = None
    except OSError as exc:  # a name too long, a loop of links, ...
        raise output_error(path, exc) from None
    if st is not None:
        for src in inputs:
            if src and _same_file(src, p):
                raise DataError(f"{path}: is also an input file; choose another output name")
        if stat.S_ISDIR(st.st_mode):
            raise DataError(f"{path}: is a folder; give a file name")
        if not stat.S_ISREG(st.st_mode):
            raise OutputError(
                f"{path}: is not a regular file (a device, FIFO or socket); writing would "
                "replace it: give the name of a file"
            )
        if not force:
            raise DataError(f"{path}: already exists; choose another name or pass --force")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise DataError(f"{path}: the folder '{parent}' does not exist")
    return p


def _same_file(a: str, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def info(args: argparse.Namespace, text: str) -> None:
    """Progress and context on stderr, unless --quiet."""
    if not getattr(args, "quiet", False):
        print(text, file=sys.stderr, flush=True)


def progress(args: argparse.Namespace, text: str) -> None:
    """A library's progress line on stderr: one line per step by default, details with -v.

    The library's convention: a step's line starts at the margin, its details (each
    candidate, each fit, each trial) are indented under it. Details are printed only
    with ``-v``; nothing is printed with ``--quiet``.
    """
    if text[:1].isspace() and not getattr(args, "verbose", False):
        return
    info(args, text)
