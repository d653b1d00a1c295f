"""Build hook: ship the documentation pages (``docs/*.md``) inside the package.

``valvewatch docs`` and the ``--help`` texts that name a page rely on an installed
valvewatch carrying them as ``valvewatch/docs/*.md``. The project's metadata is in
pyproject.toml.
"""

from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

DOCS = Path(__file__).resolve().parent / "docs"


class BuildPyWithDocs(build_py):
    """``build_py`` that also copies ``docs/*.md`` into the built package."""

    def run(self) -> None:
        super().run()
        target = Path(self.build_lib) / "valvewatch" / "docs"
        self.mkpath(str(target))
        for page in sorted(DOCS.glob("*.md")):
            self.copy_file(str(page), str(target / page.name))


setup(cmdclass={"build_py": BuildPyWithDocs})
