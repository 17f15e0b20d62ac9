"""Shared by the plan tests: a folder with the shipped vehicle files beside the plan."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

PLANS = Path(__file__).resolve().parents[2] / "testplans"


@pytest.fixture
def plan_dir(tmp_path: Path) -> Path:
    """``tmp_path`` with the shipped ``vehicles/`` in it (plans refer to them)."""
    shutil.copytree(PLANS / "vehicles", tmp_path / "vehicles")
    return tmp_path
