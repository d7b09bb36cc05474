"""Shared fixtures: the bundled flume and the reference numbers in tests/data/reference."""

from pathlib import Path

import pytest

from labwave.flume import load_flume

REPO = Path(__file__).resolve().parents[1]
REFERENCE = REPO / "tests" / "data" / "reference"


@pytest.fixture(scope="session")
def reference_dir() -> Path:
    """tests/data/reference: numbers the seed only cites, checked independently (sources in its README.md)."""
    if not REFERENCE.is_dir():
        pytest.fail(f"reference folder {REFERENCE} is missing from the checkout")
    return REFERENCE


@pytest.fixture(scope="session")
def flume():
    """The bundled IIT Bombay / HR Wallingford flume."""
    return load_flume("iitb_hr_wallingford")
