"""``valvewatch docs``: the documentation installed with the package, listed or printed.

The project's ``docs/*.md`` are copied into the package (``valvewatch/docs/``) when a
wheel is built (``setup.py``), so that an installed valvewatch carries the pages its
``--help`` texts point to. In a source tree (an editable install) the pages are read
from the tree's ``docs/`` folder.
"""

from __future__ import annotations

import argparse
import sys
import textwrap
from importlib import resources
from pathlib import Path

from .._errors import ParameterError

SUMMARY = "list the documentation installed with valvewatch, or print one page"


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "docs",
        help=SUMMARY,
        description=textwrap.dedent(
            """\
            Without NAME: list the documentation pages installed with valvewatch,
            each with its title. With NAME: print that page (Markdown) on standard
            output, e.g. 'valvewatch docs monitoring | less'."""
        ),
        epilog="examples:\n  valvewatch docs\n  valvewatch docs monitoring",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "name",
        nargs="?",
        metavar="NAME",
        help="the page: monitoring, model, ... (a file name such as monitoring.md also works)",
    )
    p.add_argument("--path", action="store_true", help="print the page's file name instead")
    p.set_defaults(func=run)


def docs_folder() -> Path:
    """The folder of the installed documentation pages (``*.md``).

    The package's own copy in an installed valvewatch; else the source tree's ``docs/``.
    """
    installed = Path(str(resources.files("valvewatch"))) / "docs"
    if installed.is_dir() and any(installed.glob("*.md")):
        return installed
    return Path(__file__).resolve().parents[3] / "docs"


def pages() -> dict[str, Path]:
    """Page name (``'monitoring'``) -> its file, in name order."""
    return {p.stem: p for p in sorted(docs_folder().glob("*.md"))}


def title_of(path: Path) -> str:
    """The page's first heading, without the ``#``."""
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.startswith("# "):
            return line[2:].strip()
    return path.stem


def run(args: argparse.Namespace) -> int:
    found = pages()
    if not found:
        raise ParameterError(f"no documentation pages are installed in {docs_folder()}")
    if args.name is None:
        width = max(len(n) for n in found)
        for name, path in found.items():
            print(f"{name:<{width}}  {title_of(path)}")
        print("\nprint one with: valvewatch docs NAME")
        return 0
    name = Path(args.name).name.removesuffix(".md")
    if name not in found:
        raise ParameterError(
            f"NAME {args.name!r}: no such page; the pages are {', '.join(found)}",
            params=("name",),
        )
    if args.path:
        print(found[name])
    else:
        sys.stdout.write(found[name].read_text(encoding="utf-8"))
    return 0
