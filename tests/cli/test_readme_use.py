"""The README's "Use" section, run as written: command by command, in an empty folder.

The commands of the section's first code block run in order in a fresh folder, each in
``bash`` with this environment's ``bin`` folder first on ``PATH`` (the set-up's activated
virtual environment). Each must exit 0 and make the files it names with ``--out``,
``--record`` or ``--example-config``, without a traceback or a RuntimeWarning. A
dashboard (``valvewatch serve``) runs until it answers on 127.0.0.1 and is then stopped;
its ``--port 8050`` is swapped for a free port so that the test does not collide with
another dashboard on this machine. The ``pip install`` line of the extras runs as
written: the extras are in the test extra, so pip finds them installed and downloads
nothing.

The block's shape is pinned: :data:`SHAPE` lists each command's first words, so that a
command added, removed or moved in the README without this test seeing it fails here.
"""

from __future__ import annotations

import os
import re
import shlex
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[2] / "README.md"

#: The first words of every command of the block, in order.
SHAPE = (
    "valvewatch simulate",
    "valvewatch simulate",
    "valvewatch inspect",
    "valvewatch train",
    "valvewatch detect",
    "valvewatch detect",
    "valvewatch detect",
    "valvewatch detect",
    "valvewatch predict",
    "valvewatch reproduce table1",
    "valvewatch reproduce fig3",
    "valvewatch reproduce fig5",
    "valvewatch reproduce small-faults",
    "valvewatch reproduce diagnosis",
    "valvewatch benchmark damadics",
    "valvewatch benchmark damadics",
    "valvewatch benchmark damadics",
    "valvewatch benchmark damadics",
    "valvewatch train",
    "valvewatch detect",
    "valvewatch simulate",
    "valvewatch loop-check",
    "valvewatch fleet simulate",
    "valvewatch fleet train",
    "valvewatch fleet detect",
    "valvewatch fleet report",
    "valvewatch fleet report",
    "pip install",
    "valvewatch demo",
    "valvewatch monitor",
    "valvewatch sim-plant",
    "valvewatch serve",
    "valvewatch serve",
    "valvewatch docs",
)
#: Longest a command may run, s (the longest, fleet train, took 205 s of wall time on a
#: loaded 2-core machine; the whole block 591 s).
COMMAND_TIMEOUT_S = 900
#: Longest a dashboard may take to answer, s.
SERVE_TIMEOUT_S = 120


def use_commands(text: str) -> list[str]:
    """The commands of the first code block under ``## Use``: continuation lines joined,
    comments and blank lines left out."""
    section = text.split("\n## Use\n", 1)[1].split("\n## ", 1)[0]
    block = section.split("```\n", 2)[1]
    commands: list[str] = []
    pending = ""
    for raw in block.splitlines():
        line = re.sub(r"\s+#.*$", "", raw) if not raw.lstrip().startswith("#") else ""
        if pending:
            line = pending + " " + line.strip()
            pending = ""
        if line.endswith("\\"):
            pending = line[:-1].rstrip()
            continue
        if line.strip():
            commands.append(line.strip())
    assert not pending, "the block ends in a continuation line"
    return commands


def _head(command: str) -> str:
    words = shlex.split(command)
    n = 3 if words[:2] in (["valvewatch", "reproduce"], ["valvewatch", "fleet"]) else 2
    if words[:3] == ["valvewatch", "benchmark", "damadics"]:
        n = 3
    return " ".join(words[:n])


def _outputs(command: str) -> list[str]:
    words = shlex.split(command)
    return [
        words[i + 1]
        for i, w in enumerate(words[:-1])
        if w in ("--out", "--record", "--example-config")
    ]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _serve(command: str, cwd: Path, env: dict[str, str]) -> None:
    port = _free_port()
    assert "--port 8050" in command
    proc = subprocess.Popen(
        ["bash", "-c", "exec " + command.replace("--port 8050", f"--port {port}")],
        cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + SERVE_TIMEOUT_S
        while True:
            assert proc.poll() is None, f"{command}: exited {proc.returncode}"
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=5) as r:
                    assert r.status == 200
                    assert "<html" in r.read().decode("utf-8", "replace").lower()
                    break
            except OSError:
                assert time.monotonic() < deadline, f"{command}: no answer on port {port}"
                time.sleep(0.5)
    finally:
        proc.terminate()
        out, _ = proc.communicate(timeout=30)
    assert "Traceback" not in out, out


def test_the_block_is_read_as_the_commands_it_shows() -> None:
    text = "\n## Use\n\n```\na --x 1   # note\n# only a comment\nb \\\n    --y 2\n\n```\n"
    assert use_commands(text) == ["a --x 1", "b --y 2"]


def test_the_use_block_has_the_shape_this_test_runs() -> None:
    commands = use_commands(README.read_text("utf-8"))
    assert tuple(_head(c) for c in commands) == SHAPE


@pytest.mark.slow
def test_the_use_section_runs_as_written_in_an_empty_folder(tmp_path) -> None:
    commands = use_commands(README.read_text("utf-8"))
    assert tuple(_head(c) for c in commands) == SHAPE
    bin_dir = str(Path(sys.executable).parent)
    env = {**os.environ, "PATH": bin_dir + os.pathsep + os.environ.get("PATH", "")}
    env.pop("PYTHONPATH", None)
    folder = tmp_path / "use"
    folder.mkdir()
    t_all = time.monotonic()
    for command in commands:
        t0 = time.monotonic()
        if command.startswith("valvewatch serve"):
            _serve(command, folder, env)
            print(f"{time.monotonic() - t0:7.1f} s  {command}")  # shown with pytest -s
            continue
        run = subprocess.run(
            ["bash", "-c", command], cwd=folder, env=env, capture_output=True, text=True,
            timeout=COMMAND_TIMEOUT_S,
        )  # fmt: skip
        assert run.returncode == 0, f"{command}: exit {run.returncode}\n{run.stderr[-3000:]}"
        assert "Traceback" not in run.stderr, run.stderr
        assert "RuntimeWarning" not in run.stderr, run.stderr  # numpy's, as from a bad cast
        for out in _outputs(command):
            assert (folder / out).exists(), f"{command}: made no {out}"
        print(f"{time.monotonic() - t0:7.1f} s  {command}")
    print(f"{time.monotonic() - t_all:7.1f} s  in all")
