"""How every command, page and file writes a count: one ``plural`` for the whole package.

>>> plural(1, "alarm"), plural(2, "valve"), plural(0, "segment"), plural(3, "analysis")
('1 alarm', '2 valves', '0 segments', '3 analyses')
"""

from __future__ import annotations

__all__ = ["plural"]

_PLURALS = {"analysis": "analyses"}


def plural(n: int, noun: str, many: str | None = None) -> str:
    """``n`` and ``noun``, in the plural unless ``n`` is 1 (``many``: the plural form when
    it is not ``noun + 's'``)."""
    if n == 1:
        return f"1 {noun}"
    return f"{n} {many or _PLURALS.get(noun, noun + 's')}"
