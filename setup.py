"""Build hook: ship the repository's cycle library and test plans inside the package.

``cycles/`` and ``testplans/`` stay at the repository root (where the README's commands name
them); a (non-editable) build copies them to ``edtest/_shipped/`` so that an installed edtest
finds its cycles and plans (:mod:`edtest.shipped`). Everything else is in pyproject.toml.
"""

from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

SHIPPED = ("cycles", "testplans")


class BuildPyWithShipped(build_py):
    """build_py, then the shipped folders copied into ``edtest/_shipped/``."""

    def run(self) -> None:
        super().run()
        root = Path(__file__).resolve().parent
        for name in SHIPPED:
            for src in sorted((root / name).rglob("*")):
                if src.is_file() and "__pycache__" not in src.parts:
                    dst = Path(self.build_lib) / "edtest" / "_shipped" / src.relative_to(root)
                    self.mkpath(str(dst.parent))
                    self.copy_file(str(src), str(dst))


setup(cmdclass={"build_py": BuildPyWithShipped})
