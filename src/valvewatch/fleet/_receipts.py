"""Receipts: what a fleet job read and wrote, so that a re-run skips what is current.

A receipt is a JSON file written last, atomically, after the job's outputs: the kind of
job, the name of its valve or loop, its options' hash, every input's size and
modification time (named relative to a base folder, so that a receipt stays valid when
the whole tree is moved or copied with its times), every output's size, and the job's
result. A job is current when its receipt says so of the inputs and outputs as they are.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .. import __version__
from .._atomic import atomic_path

__all__ = ["RECEIPT_FORMAT", "RECEIPT_VERSION", "file_stat", "kept_result", "write_receipt"]

RECEIPT_FORMAT = "valvewatch-fleet-receipt"
RECEIPT_VERSION = 1


def file_stat(path: str | os.PathLike[str], base: str) -> dict[str, Any]:
    """Size and modification time of an input, named relative to ``base``."""
    st = os.stat(path)
    return {"path": os.path.relpath(path, base), "size": st.st_size, "mtime_ns": st.st_mtime_ns}


def kept_result(
    receipt: Path, *, kind: str, options: str, inputs: list[dict[str, Any]], out: str
) -> dict[str, Any] | None:
    """The result ``receipt`` keeps when it is of this ``kind`` and ``options``, its
    inputs are ``inputs`` and its outputs (below ``out``) have their sizes; else None."""
    try:
        doc = json.loads(receipt.read_text(encoding="utf-8"))
        if doc.get("format") != RECEIPT_FORMAT or doc.get("version") != RECEIPT_VERSION:
            return None
        if doc.get("kind") != kind or doc.get("options") != options:
            return None
        if doc.get("inputs") != inputs:
            return None
        for o in doc.get("outputs", []):
            if os.stat(Path(out) / o["path"]).st_size != o["size"]:
                return None
        result = doc.get("result")
        return result if isinstance(result, dict) else None
    except (OSError, ValueError, KeyError, TypeError):
        return None


def write_receipt(
    receipt: Path,
    *,
    kind: str,
    name: tuple[str, str],
    options: str,
    inputs: list[dict[str, Any]],
    outputs: Sequence[Path],
    out: str,
    result: dict[str, Any],
) -> None:
    """Write ``receipt`` atomically: ``name`` is ``(key, value)``, e.g. ``("valve",
    "V001")``; ``outputs`` are the job's files below ``out``, written before it."""
    doc = {
        "format": RECEIPT_FORMAT,
        "version": RECEIPT_VERSION,
        "package_version": __version__,
        "kind": kind,
        name[0]: name[1],
        "options": options,
        "inputs": inputs,
        "outputs": [{"path": str(p.relative_to(out)), "size": os.stat(p).st_size} for p in outputs],
        "result": result,
    }
    receipt.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(receipt) as tmp:
        Path(tmp).write_text(json.dumps(doc, indent=1, allow_nan=False), encoding="utf-8")
