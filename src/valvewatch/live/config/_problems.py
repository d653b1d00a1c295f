"""The problems found in a monitor configuration file, gathered and raised as one line."""

from __future__ import annotations

from ..._errors import ParameterError

__all__ = ["ConfigError", "Problems"]


class ConfigError(ParameterError):
    """The monitor's configuration file has a problem (all problems in one line)."""

    names_parameters = False  # its names are the file's keys (input_range), not options


class Problems:
    """Every problem of one file, each with the table and key where it was found."""

    def __init__(self, path: str) -> None:
        self.path = path
        self.items: list[str] = []

    def add(self, where: str, text: str) -> None:
        self.items.append(f"{where}: {text}")

    def raise_if_any(self) -> None:
        if self.items:
            n = len(self.items)
            head = f"{self.path}: " + ("" if n == 1 else f"{n} problems: ")
            raise ConfigError(head + "; ".join(self.items))
