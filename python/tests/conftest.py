"""Shared paths: the scenarios shipped in data/scenarios, at the repository's root."""

from pathlib import Path

import pytest

SCENARIOS = Path(__file__).resolve().parents[2] / "data" / "scenarios"


@pytest.fixture
def scenarios() -> Path:
    return SCENARIOS
