"""Tuned drives (labwave.tuning.shape): the theory's stroke times a correction with fixed ends."""

from __future__ import annotations

import numpy as np
import pytest

from labwave.errors import ConfigError
from labwave.theory import get_theory
from labwave.tuning.shape import parse_coefficients, format_coefficients, shaped_trajectory, tuned_programme
from labwave.wavemaker import violations
from labwave.wavemaker.trajectory import stroke_trajectory

BASE = stroke_trajectory(get_theory("rayleigh").from_epsilon(0.3, 0.3), "gm")


def test_no_coefficients_is_the_theory_drive():
    assert shaped_trajectory(BASE, ()) is BASE
    assert shaped_trajectory(BASE, [0.0, 0.0]) is BASE


def test_the_shape_keeps_the_ends_and_its_velocity_and_acceleration_are_its_positions_derivatives():
    c = [0.05, -0.08, 0.04]
    tr = shaped_trajectory(BASE, c)
    assert tr.x[0] == pytest.approx(BASE.x[0], abs=1e-12) and tr.x[-1] == pytest.approx(BASE.x[-1], abs=1e-12)
    assert tr.u[0] == pytest.approx(0.0, abs=1e-3 * BASE.peak_velocity)
    assert np.max(np.abs(tr.x - BASE.x)) > 0.01 * BASE.stroke  # it does change the motion
    # independent: differences of the node table
    u_fd = np.gradient(tr.x, tr.t)
    a_fd = np.gradient(tr.u, tr.t)
    assert np.max(np.abs(u_fd - tr.u)) < 2e-3 * tr.peak_velocity
    assert np.max(np.abs(a_fd - tr.a)[5:-5]) < 1e-2 * tr.peak_acceleration


def test_a_shape_that_reverses_the_paddle_is_refused():
    with pytest.raises(ConfigError, match="reverse during the stroke"):
        shaped_trajectory(BASE, [1.5])


def test_a_tuned_programme_is_limit_checked_as_sent(flume):
    p = tuned_programme(flume, "rayleigh", "gm", 0.3, 0.3, [0.05, -0.05])
    assert not violations(p)
    holds = np.flatnonzero(p.phase == "hold")
    assert p.x[holds[0]] == pytest.approx(BASE.x_start, abs=1e-12)  # the stroke's ends are the theory's
    assert p.x[holds[-1]] == pytest.approx(BASE.x_end, abs=1e-12)


def test_coefficients_round_trip_through_their_text():
    c = (0.0123456789, -1e-5, 0.2)
    assert parse_coefficients(format_coefficients(c)) == pytest.approx(c, rel=1e-9)
    assert parse_coefficients("") == ()
    with pytest.raises(ConfigError):
        parse_coefficients("0.1,abc")


def test_a_tuned_drive_file_is_read_back_as_the_same_drive(tmp_path, flume):
    from labwave.tuning import read_tuned_drive
    from labwave.wavemaker import read_drive_file, write_drive_file

    c = (0.02, -0.013, 0.0015)
    p = tuned_programme(flume, "fenton", "gm", 0.3, 0.302, c)
    path = write_drive_file(p, tmp_path / "tuned.csv", notes={"shape_coefficients": format_coefficients(c),
                                                                "target_amplitude_m": "0.09"})
    drive = read_tuned_drive(path)
    assert drive.coefficients == pytest.approx(c, rel=1e-9)
    assert drive.epsilon_drive == pytest.approx(0.302, rel=1e-6) and drive.target_amplitude == 0.09
    again = drive.programme()
    assert np.max(np.abs(again.x - read_drive_file(path).x)) < 1e-7  # the file's 0.1 µm rounding
