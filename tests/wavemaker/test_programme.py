"""The full programme as sent, its limit checks, the feasibility envelope and the drive file."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from labwave.errors import ConfigError, IngestError, LimitError
from labwave.theory import THEORIES, get_theory
from labwave.wavemaker import (build_programme, check_limits, feasibility_envelope,
                               max_feasible_epsilon, read_drive_file, write_drive_file)


@pytest.fixture(scope="module")
def programme(flume):
    return build_programme(flume, get_theory("rayleigh").from_epsilon(0.3, 0.3), "gm")


def test_phases_and_durations(programme, flume):
    p = programme
    changes = np.flatnonzero(p.phase[1:] != p.phase[:-1]) + 1
    labels = [p.phase[0]] + [p.phase[i] for i in changes]
    assert labels == ["ramp", "hold", "stroke", "hold", "retract"]
    starts = np.r_[0.0, p.t[changes]]
    durations = np.diff(np.r_[starts, p.t[-1]])
    dt = 1 / flume.controller_rate
    expected = [flume.ramp, flume.hold_before, p.trajectory.duration, flume.hold_after, flume.retract]
    assert durations == pytest.approx(expected, abs=dt + 1e-9)
    assert np.allclose(np.diff(p.t[:-1]), dt)
    assert p.trigger_time == pytest.approx(flume.ramp + flume.hold_before)


def test_programme_starts_and_ends_at_mid_stroke_and_holds_still(programme):
    p = programme
    assert p.x[0] == 0.0 and p.x[-1] == pytest.approx(0.0, abs=1e-12)
    holds = p.phase == "hold"
    before = holds & (p.t < p.trigger_time)
    assert np.all(p.x[before] == p.trajectory.x_start)
    assert np.all(p.x[holds & (p.t > p.trigger_time)] == p.trajectory.x_end)
    stroke = p.phase == "stroke"
    assert np.allclose(p.x[stroke], p.trajectory.position(p.t[stroke] - p.trigger_time))


def test_no_jumps_at_the_joins(programme, flume):
    p = programme
    dt = np.diff(p.t)
    # position steps within what the velocity limit allows, velocity steps within the acceleration limit
    assert np.all(np.abs(np.diff(p.x)) <= flume.max_velocity * dt)
    assert np.all(np.abs(np.diff(p.velocity)) <= flume.max_acceleration * dt)
    # and the linear moves really are linear between their blends
    ramp = (p.phase == "ramp") & (p.t > flume.ramp_blend + 0.1) & (p.t < flume.ramp - flume.ramp_blend - 0.1)
    assert np.ptp(p.velocity[ramp]) < 1e-9


def test_seed_cases_accepted_at_0_3_m(flume):
    # the seed ran all four theories by both methods at ε = 0.6, d = 0.3 m on this flume: every programme is
    # accepted, and its position, velocity and acceleration lie within the profile's limits
    for name in ("boussinesq", "rayleigh", "grimshaw", "fenton"):
        for method in ("gm", "mmtm"):
            p = build_programme(flume, get_theory(name).from_epsilon(0.3, 0.6), method)
            assert check_limits(p) is p
            assert np.max(np.abs(p.x)) <= flume.half_stroke
            assert np.max(np.abs(p.velocity)) <= flume.max_velocity
            assert np.max(np.abs(p.acceleration)) <= flume.max_acceleration
            assert 0.0 < p.trajectory.stroke <= flume.total_stroke
    # and the stroke is the wave's: Goring's S = 4√(A(A + d)/3) for Rayleigh's wave (A = 0.18 m, d = 0.3 m)
    rayleigh = build_programme(flume, get_theory("rayleigh").from_epsilon(0.3, 0.6), "gm")
    assert rayleigh.trajectory.stroke == pytest.approx(4 * np.sqrt(0.18 * 0.48 / 3), rel=1e-6)


def test_epsilon_0_6_at_half_metre_refused_on_stroke(flume):
    wave = get_theory("rayleigh").from_epsilon(0.5, 0.6)
    with pytest.raises(LimitError) as err:
        check_limits(build_programme(flume, wave, "gm"))
    e = err.value
    assert e.limit == "stroke" and "stroke" in str(e)
    assert abs(e.value) > flume.half_stroke and e.allowed == flume.half_stroke
    assert "400.0 mm" in str(e) and "largest feasible" in str(e).lower()
    # the largest feasible ε really is the edge: feasible just below, refused just above
    best = e.max_feasible_epsilon
    assert 0.2 < best < 0.6
    check_limits(build_programme(flume, get_theory("rayleigh").from_epsilon(0.5, best), "gm"))
    with pytest.raises(LimitError):
        check_limits(build_programme(flume, get_theory("rayleigh").from_epsilon(0.5, best + 0.005), "gm"))


def test_max_feasible_stroke_bound_is_analytic(flume):
    # Rayleigh GM: the ramp reaches −0.9999·S/2 ... the stroke binds where S/2 = 0.4 m, S = 4√(A(A+d)/3)
    d = 0.6
    best = max_feasible_epsilon(flume, "rayleigh", "gm", d)
    # solve 2√(A(A+d)/3) = 0.4 for A
    a = (-d + np.sqrt(d * d + 4 * 3 * 0.04)) / 2
    assert best == pytest.approx(a / d, abs=2e-3)


def test_envelope_shape(flume):
    env = feasibility_envelope(flume, [0.3, 0.6], theories=["rayleigh", "fenton"])
    assert env.dims == ("theory", "method", "depth")
    assert np.all(env.sel(depth=0.6) < env.sel(depth=0.3))  # deeper water: less ε for the same stroke


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(theory=st.sampled_from(sorted(THEORIES)), method=st.sampled_from(["gm", "mmtm"]),
       depth=st.floats(0.1, 0.8), epsilon=st.floats(0.05, 0.8))
def test_property_exported_programmes_lie_within_limits(flume, theory, method, depth, epsilon):
    wave = get_theory(theory).from_epsilon(depth, epsilon)
    if not wave.validity().ok:
        with pytest.raises(ConfigError):
            wave.check()
        return
    p = build_programme(flume, wave, method)
    try:
        check_limits(p)
    except LimitError as e:
        assert e.limit in ("stroke", "velocity", "acceleration") and e.limit in str(e)
        assert e.max_feasible_epsilon < epsilon
        return
    assert np.max(np.abs(p.x)) <= flume.half_stroke
    assert np.max(np.abs(p.velocity)) <= flume.max_velocity
    assert np.max(np.abs(p.acceleration)) <= flume.max_acceleration


def test_drive_file_round_trip(programme, tmp_path):
    path = tmp_path / "drive.csv"
    write_drive_file(programme, path)
    drive = read_drive_file(path)
    assert drive.header["theory"] == "rayleigh" and drive.header["method"] == "gm"
    assert float(drive.header["stroke_m"]) == pytest.approx(programme.trajectory.stroke, rel=1e-5)
    assert np.allclose(drive.x, programme.x, atol=1e-8)  # written to 0.01 µm
    tr, sampled = programme.trajectory, drive.trajectory
    t = np.linspace(0, tr.duration, 500)
    assert np.max(np.abs(sampled.position(t) - tr.position(t))) < 1e-6
    lines = path.read_text().splitlines()
    header_row = next(line for line in lines if not line.startswith("#"))
    assert header_row.startswith("time_s,position_mm")


def test_drive_file_header_numbers(programme, tmp_path):
    path = tmp_path / "drive.csv"
    write_drive_file(programme, path)
    drive = read_drive_file(path)
    assert drive.number("depth_m") == 0.3 and drive.number("epsilon") == pytest.approx(0.3, rel=1e-6)
    assert drive.trajectory.tau == pytest.approx(programme.trajectory.tau, rel=1e-5)  # written to 6 digits
    assert drive.number("no_such_key", 1.5) == 1.5
    with pytest.raises(IngestError, match="has no 'no_such_key'"):
        drive.number("no_such_key")
    lines = path.read_text().splitlines()
    k = next(i for i, line in enumerate(lines) if line.startswith("# epsilon:"))
    lines[k] = "# epsilon: about 0.3"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(IngestError, match="epsilon: expected a number, got 'about 0.3'") as err:
        read_drive_file(path).number("epsilon")
    assert err.value.line == k + 1 and err.value.path == str(path)


def test_drive_file_not_overwritten(programme, tmp_path):
    path = tmp_path / "drive.csv"
    path.write_text("precious")
    with pytest.raises(ConfigError, match="exists"):
        write_drive_file(programme, path)
    assert path.read_text() == "precious"
    write_drive_file(programme, path, force=True)
    assert path.read_text().startswith("# labwave_version")


def test_bad_drive_file_names_the_line(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("# theory: rayleigh\ntime_s,position_mm,phase\n0.0,0.0,stroke\n0.01,abc,stroke\n")
    with pytest.raises(IngestError, match="bad.csv"):
        read_drive_file(path)


def test_drive_file_errors_name_the_true_line(programme, tmp_path):
    good = tmp_path / "good.csv"
    write_drive_file(programme, good)
    lines = good.read_text().splitlines()
    first_data = next(i for i, line in enumerate(lines) if line.startswith("time_s")) + 2  # 1-based
    broken = lines[:first_data + 2] + [""] + lines[first_data + 2:first_data + 5] + ["0.5,abc,stroke"]
    path = tmp_path / "broken.csv"
    path.write_text("\n".join(broken) + "\n")
    with pytest.raises(IngestError) as err:
        read_drive_file(path)
    assert err.value.line == first_data + 3  # the blank line is named, not skipped
    binary = tmp_path / "binary.csv"
    binary.write_bytes(b"\xff\xfe\x00\x01" * 20)
    with pytest.raises(IngestError, match="not a text drive file"):
        read_drive_file(binary)
