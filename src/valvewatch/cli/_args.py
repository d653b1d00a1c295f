"""Argument parsing for the commands: one-line usage errors and the types of option values."""

from __future__ import annotations

import argparse
import math
from typing import NoReturn


class UsageError(Exception):
    """A command-line option has a value the command cannot use."""


class VWArgumentParser(argparse.ArgumentParser):
    """argparse that reports a usage error in one line (and exit status 2) instead of exiting.

    Descriptions and epilogs may write a percent sign as ``%%`` whatever the
    formatter: argparse only %-formats them when they mention ``%(prog)s``, so
    the escape is undone here for the others, and ``%%`` means ``%`` everywhere.
    """

    def format_help(self) -> str:
        for attr in ("description", "epilog"):
            text = getattr(self, attr)
            if text and "%%" in text and "%(prog)" not in text:
                setattr(self, attr, text.replace("%%", "%"))
        return super().format_help()

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{self.prog}: error: {message} (see '{self.prog} --help')")


def positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a positive whole number, got {text!r}"
        ) from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a positive whole number, got {text!r}")
    return v


def nonneg_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {text!r}")
    return v


def finite_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return v


def positive_float(text: str) -> float:
    v = finite_float(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return v


def nonneg_float(text: str) -> float:
    v = finite_float(text)
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}")
    return v


def fraction(text: str) -> float:
    v = finite_float(text)
    if not 0 <= v < 1:
        raise argparse.ArgumentTypeError(f"expected a fraction in [0, 1), got {text!r}")
    return v


def even_int(text: str) -> int:
    """A trial count: even, >= 2 (half normal, half faulty)."""
    v = positive_int(text)
    if v < 2 or v % 2:
        raise argparse.ArgumentTypeError(
            f"expected an even number >= 2 (half normal, half faulty), got {text!r}"
        )
    return v


def open_fraction(text: str) -> float:
    """A fraction strictly between 0 and 1."""
    v = fraction(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"expected a fraction in (0, 1), got {text!r}")
    return v


def value_range(text: str) -> tuple[float, float]:
    parts = text.split(",")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"expected LO,HI (two numbers), got {text!r}")
    lo, hi = (finite_float(p.strip()) for p in parts)
    if lo == hi:
        raise argparse.ArgumentTypeError(f"LO and HI must differ, got {text!r}")
    return lo, hi


def delimiter_text(text: str) -> str:
    """``tab``, ``\\t``, ``comma``, ``semicolon`` or a single character."""
    named = {"tab": "\t", "\\t": "\t", "comma": ",", "semicolon": ";", "space": " ", "pipe": "|"}
    d = named.get(text.lower(), text)
    if len(d) != 1 or d in "\r\n\"'":
        raise argparse.ArgumentTypeError(
            f"expected one character, 'tab', 'comma' or 'semicolon', got {text!r}"
        )
    return d


def text_list(text: str) -> tuple[str, ...]:
    """Comma-separated texts: ``"Bad Value,Frozen"``."""
    return tuple(t.strip() for t in text.split(",") if t.strip())
