"""Shared fixtures of the sweep tests: the bundled IITB profile and cheap copies of it."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def iitb_profile() -> Path:
    """The bundled IIT Bombay / HR Wallingford profile's file."""
    return REPO / "hardware_profiles" / "iitb_hr_wallingford.toml"


@pytest.fixture
def short_profile(tmp_path, iitb_profile) -> Path:
    """The IITB profile with its gauges replaced by two near the paddle (short, cheap twin runs)."""
    text = iitb_profile.read_text(encoding="utf-8")
    head = text[: text.index("[[gauges]]")].replace('name = "iitb_hr_wallingford"', 'name = "short_test"')
    gauge = ('[[gauges]]\nname = "{0}"\nposition = "{1} m"\nrange = "600 mm"\nresolution = "0.1 mm"\n'
             'gain = "1 mm/mm"\noffset = "0 mm"\n\n')
    path = tmp_path / "short_test.toml"
    path.write_text(head + gauge.format("G1", 1.5) + gauge.format("G2", 4.5), encoding="utf-8")
    return path
