"""Publishing a finished temporary file under its final name."""

from __future__ import annotations

import os


def _default_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def publish(tmp: str | os.PathLike[str], dest: str | os.PathLike[str]) -> None:
    """Give ``tmp`` the permissions of a newly created file and rename it to ``dest``.

    Temporary files are created private (mode 0600); the published file gets the mode
    that ``open`` would have given it under the current umask.
    """
    os.chmod(tmp, _default_mode())
    os.replace(tmp, dest)
