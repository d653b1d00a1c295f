"""The ``valvewatch`` program runs BLAS on one thread unless the user set the thread
count; a call of ``main`` from Python leaves the environment alone."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from valvewatch.cli import BLAS_THREADS, main, one_blas_thread

PROGRAM = """
import os, sys
from valvewatch.cli import main
sys.argv = ["valvewatch", "--version"]
main()
import numpy
print(" ".join(os.environ.get(n, "-") for n in {names!r}))
"""


def _program(env: dict[str, str]) -> list[str]:
    code = PROGRAM.format(names=BLAS_THREADS)
    out = subprocess.run([sys.executable, "-c", code], env=env, check=True,
                         capture_output=True, text=True).stdout  # fmt: skip
    return out.splitlines()[-1].split()


def _clean() -> dict[str, str]:
    return {k: v for k, v in os.environ.items() if k not in BLAS_THREADS}


def test_the_program_sets_one_blas_thread() -> None:
    assert _program(_clean()) == ["1"] * len(BLAS_THREADS)


def test_a_thread_count_the_user_set_is_kept() -> None:
    assert _program({**_clean(), "OPENBLAS_NUM_THREADS": "2"})[0] == "2"


def test_main_called_with_arguments_changes_nothing(monkeypatch, capsys) -> None:
    for name in BLAS_THREADS:
        monkeypatch.delenv(name, raising=False)
    assert main(["--version"]) == 0
    assert not any(name in os.environ for name in BLAS_THREADS)


@pytest.mark.parametrize("given", [{}, {"MKL_NUM_THREADS": "4"}])
def test_one_blas_thread_fills_only_what_is_unset(given) -> None:
    env = dict(given)
    one_blas_thread(env)
    assert env == {n: given.get(n, "1") for n in BLAS_THREADS}
