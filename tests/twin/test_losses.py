"""Boundary layers and paddle leakage in the fast twin models (labwave.twin.losses)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from labwave.errors import ConfigError
from labwave.flume import load_flume, water_kinematic_viscosity
from labwave.theory.damping import keulegan_loss_pct
from labwave.twin.losses import BoundaryLayer, resolve_losses, steady_history
from labwave.twin.scene import make_scene
from labwave.twin.verification.keulegan import placed_wave_damping


@pytest.fixture(scope="module")
def flume():
    return load_flume("iitb_hr_wallingford")


def _half_derivative_fft(t, u):
    """√(iω) û back in time: the Caputo half-derivative of a pulse that starts and ends at rest."""
    n = 1 << 16
    span = 8.0 * (t[-1] - t[0])
    ts = t[0] - 0.5 * span + np.arange(n) * span / n
    us = np.interp(ts, t, u, left=0.0, right=0.0)
    om = 2.0 * np.pi * np.fft.fftfreq(n, span / n)
    return np.interp(t, ts, np.real(np.fft.ifft(np.fft.fft(us) * np.sqrt(1j * om + 0j))))


def test_memory_sum_is_the_half_derivative():
    """The exponential sum in RK4 against the exact √(iω) (FFT): the work ∫u τ dt, which sets the damping."""
    dt = 0.01
    layer = BoundaryLayer.for_step(1.0, 1.0, dt)
    t = np.arange(0.0, 30.0, dt)
    pulse = lambda s: 1.0 / np.cosh(2.0 * (s - 10.0)) ** 2  # noqa: E731
    z = np.zeros((1, layer.modes))
    tau = np.empty(t.size)
    for i, ti in enumerate(t):
        tau[i] = layer.stress(np.array([pulse(ti)]), z)[0]
        f = lambda s, zz: layer.memory_rate(np.array([pulse(s)]), zz)  # noqa: E731
        k1 = f(ti, z)
        k2 = f(ti + dt / 2, z + dt / 2 * k1)
        k3 = f(ti + dt / 2, z + dt / 2 * k2)
        k4 = f(ti + dt, z + dt * k3)
        z = z + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    exact = _half_derivative_fft(t, pulse(t))
    work, work_exact = np.sum(tau * pulse(t)) * dt, np.sum(exact * pulse(t)) * dt
    assert work == pytest.approx(work_exact, rel=5e-3)
    # the shape too, up to the truncated fast tail (an added-mass term in phase with u_t)
    assert np.max(np.abs(tau - exact)) < 0.1 * np.max(np.abs(exact))


def test_steady_history_matches_direct_quadrature():
    """z_k(x) = ∫₀^∞ e^(−s τ) P(x − x_c + c τ) dτ, by direct quadrature at a few nodes and rates."""
    x = np.linspace(0.0, 10.0, 201)
    profile = lambda r: 0.3 / np.cosh(1.2 * r) ** 2  # noqa: E731
    rates = np.array([1e-3, 0.3, 5.0, 80.0])
    z = steady_history(x, profile(x - 6.0), 6.0, 2.0, rates, step=0.002)
    tau = np.linspace(0.0, 40.0, 400001)
    for i in (60, 120, 150):
        for k, s in enumerate(rates):
            direct = np.trapezoid(np.exp(-s * tau) * profile(x[i] - 6.0 + 2.0 * tau), tau)
            assert z[i, k] == pytest.approx(direct, rel=2e-3, abs=1e-9)


def test_losses_choice_and_errors(flume):
    assert resolve_losses(None, flume) == "walls"
    assert resolve_losses("NONE", flume) == "none"
    with pytest.raises(ConfigError, match="walls, none"):
        resolve_losses("bed", flume)


@pytest.fixture(scope="module")
def placed():
    """SGN, ε = 0.3, 20 d: walls of 1 m, the bed alone, and 4 ν."""
    out = {}
    for key, width, nu in (("walls", 1.0, 1e-6), ("bed", math.inf, 1e-6), ("bed4", math.inf, 4e-6)):
        out[key] = placed_wave_damping("sgn", 0.3, 0.3, width, nu=nu, resolution=4.0, distance_depths=20.0,
                                       margin_depths=12.0)
    return out


def test_damping_scales_as_the_laminar_law(placed):
    """Loss ∝ √ν (a laminar layer) and (1 + 2h/B) with the side walls: the factors of Keulegan's law."""
    # measured 1.88 at ε = 0.3 over 20 d (1.99 at ε = 0.1 over 40 d): the crest's response lags the
    # energy's loss (which is exactly ∝ √ν) the more, the faster the loss
    assert placed["bed4"].loss / placed["bed"].loss == pytest.approx(2.0, rel=0.08)
    # the walls' wetted height is h = d + η, not d: under the crest a little more than 2d/B
    factor = placed["walls"].loss / placed["bed"].loss
    assert 1.6 <= factor <= 1.6 * 1.06


def test_placed_wave_loss_beside_keulegan(placed):
    """Keulegan's eq. 32 is weakly nonlinear and adiabatic; the fully nonlinear wave loses less
    (measured over 20 d at ε = 0.3: 0.54 of his loss, SGN and potential alike;
    docs/validation/losses_validation.md). The loss is Keulegan's order, not his number."""
    r = placed["walls"]
    assert r.keulegan_loss == pytest.approx(keulegan_loss_pct(r.start_amplitude / 0.3, r.distance / 0.3, 0.3, 1.0)
                                            / 100, rel=1e-9)
    assert 0.45 < r.ratio < 0.65


def test_sgn_and_potential_agree_on_the_loss():
    """Two models, one boundary layer: the potential model's bed layer sees the bed velocity, its walls'
    the depth mean, SGN's both the depth mean."""
    sgn = placed_wave_damping("sgn", 0.3, 0.3, 1.0, resolution=4.0, distance_depths=12.0, margin_depths=10.0)
    pot = placed_wave_damping("potential", 0.3, 0.3, 1.0, resolution=3.0, distance_depths=12.0, margin_depths=10.0)
    assert pot.loss == pytest.approx(sgn.loss, rel=0.06)


@pytest.fixture(scope="module")
def short_scene(flume):
    return make_scene(flume, "rayleigh", "gm", 0.3, 0.3, gauges=[("x10d", 3.0), ("x20d", 6.0)], tolerance=0.05)


def test_sgn_energy_balance_with_walls(short_scene):
    """What the layers take is what the piston gave minus what the water keeps: volume is kept exactly."""
    from labwave.twin.sgn import run_sgn

    ds = run_sgn(short_scene, resolution=4.0, progress=False, losses="walls")
    assert ds.attrs["losses"] == "walls" and ds.attrs["kinematic_viscosity"] == 1e-6
    assert ds.attrs["wall_width"] == 1.0
    assert abs(ds.attrs["volume_error"]) < 1e-6


def test_losses_none_is_the_inviscid_model(short_scene):
    """losses='none' runs the unchanged inviscid path: bit-identical gauges."""
    from labwave.twin.run import run_twin
    from labwave.twin.sgn import run_sgn

    plain = run_sgn(short_scene, resolution=4.0, progress=False)
    twin = run_twin(short_scene, "sgn", progress=False, resolution=4.0, losses="none")
    assert np.array_equal(plain["eta"].values, twin["eta"].values)
    assert twin.attrs["losses"] == "none"
    walls = run_twin(short_scene, "sgn", progress=False, resolution=4.0)
    assert walls.attrs["losses"] == "walls"                      # the twin's default
    assert 0.0 < 1.0 - float(walls["eta"][1].max()) / float(plain["eta"][1].max()) < 0.02


def displaced_fraction(scene, ds) -> float:
    """The volume the piston displaces, d S, over the still tank's water, d (L − X_p(0)), that volume_error
    divides by: bounds on the water kept relative to d S, times this, bound volume_error."""
    stroke = float(scene.trajectory.x_end - scene.trajectory.x_start)
    return stroke / (float(ds.attrs["domain_length"]) - float(ds["paddle_x"][0]))


def test_potential_with_walls_and_its_energy_budget(short_scene):
    """Energy + dissipated = piston work in the potential model with boundary layers."""
    from labwave.twin.potential import run_potential

    ds = run_potential(short_scene, resolution=3.0, progress=False, losses="walls")
    assert ds.attrs["dissipated"] > 0
    assert abs(ds.attrs["energy_error"]) < 2e-3
    assert abs(ds.attrs["volume_error"]) < 1e-3 * displaced_fraction(short_scene, ds)


def test_leak_keeps_the_volume_and_lowers_the_wave(short_scene):
    from labwave.twin.sgn import run_sgn

    gap = dataclasses.replace(short_scene, gap=0.005)
    with pytest.raises(ConfigError, match="leak=True"):
        run_sgn(gap, resolution=4.0, progress=False)
    tight = run_sgn(short_scene, resolution=4.0, progress=False)
    leaky = run_sgn(gap, resolution=4.0, progress=False, leak=True)
    assert leaky.attrs["leaked_volume"] < 0                     # towards the back of the piston
    assert abs(leaky.attrs["volume_error"]) < 1e-5
    loss = 1.0 - float(leaky["eta"][0].max()) / float(tight["eta"][0].max())
    assert 0.005 < loss < 0.2


def test_chooser_runs_a_gap_in_a_fast_model_when_the_tolerance_allows(flume):
    from labwave.twin.losses import LEAK_AMPLITUDE_ERROR
    from labwave.twin.run import choose_model, plan_twin

    loose = make_scene(flume, "rayleigh", "gm", 0.3, 0.1, gap=0.005, tolerance=0.2)
    model, reason = choose_model(loose)
    assert model in ("sgn", "potential") and "leak model" in reason
    assert choose_model(loose, leak=False)[0] == "sph"
    tight = make_scene(flume, "rayleigh", "gm", 0.3, 0.3, gap=0.005, tolerance=0.5 * LEAK_AMPLITUDE_ERROR)
    # nothing meets the tolerance: the leak model is still more accurate than SPH at its finest sized ny
    model, reason = choose_model(tight)
    assert model == "potential" and "the most accurate" in reason and "leak model" in reason
    assert choose_model(tight, leak=True)[0] in ("sgn", "potential")
    plan = plan_twin(loose)
    assert plan.leak and plan.losses == "walls"
    with pytest.raises(ConfigError, match="no boundary-layer losses"):
        plan_twin(loose, "sph", losses="walls")
    assert plan_twin(loose, "sph", resolution=16).losses == "none"


def test_a_profile_side_gap_runs_through_the_leak_model(flume, short_scene):
    """A side gap (profile key) is a 3-D leak: only the leak model carries it, so the chooser takes a
    fast model with the leak on, SPH (2-D) is refused when forced, and the run loses water past the paddle."""
    from labwave.twin.run import plan_twin, run_twin

    sided = dataclasses.replace(flume, side_gap=0.003)
    scene = dataclasses.replace(short_scene, flume=sided)
    plan = plan_twin(scene)
    assert plan.model in ("sgn", "potential") and plan.leak and "side gap of 3 mm" in plan.reason
    with pytest.raises(ConfigError, match="side gap"):
        plan_twin(scene, "sph", resolution=16, losses="none")
    ds = run_twin(scene, model="sgn", resolution=4.0, losses="none", progress=False)
    assert ds.attrs["side_gap"] == pytest.approx(0.003) and ds.attrs["leaked_volume"] < 0


def test_profile_viscosity_keys(tmp_path):
    base = load_flume("iitb_hr_wallingford")
    text = open(base.source, encoding="utf-8").read()
    assert base.viscosity == 1.0e-6
    warm = tmp_path / "warm.toml"
    warm.write_text(text.replace('kinematic_viscosity = "1.0e-6 m2/s"', 'water_temperature = "303.15 K"'),
                    encoding="utf-8")
    assert load_flume(warm).water_temperature == pytest.approx(30.0)
    # IAPWS (2008 viscosity, 1995 density): ν(30 °C) = 797.3e-6 / 995.65 m²/s
    assert load_flume(warm).viscosity == pytest.approx(797.3e-6 / 995.65, rel=5e-3)
    both = tmp_path / "both.toml"
    both.write_text(text.replace('kinematic_viscosity = "1.0e-6 m2/s"',
                                 'kinematic_viscosity = "1.0e-6 m2/s"\nwater_temperature = "20 degC"'),
                    encoding="utf-8")
    with pytest.raises(ConfigError, match="not both"):
        load_flume(both)
    hot = tmp_path / "hot.toml"
    hot.write_text(text.replace('kinematic_viscosity = "1.0e-6 m2/s"', 'water_temperature = "120 degC"'),
                   encoding="utf-8")
    with pytest.raises(ConfigError, match="tank.water_temperature"):
        load_flume(hot)


@pytest.mark.parametrize("celsius, mu, rho", [(10.0, 1305.9e-6, 999.70), (20.0, 1001.6e-6, 998.21)])
def test_water_viscosity_against_iapws(celsius, mu, rho):
    assert water_kinematic_viscosity(celsius) == pytest.approx(mu / rho, rel=6e-3)


def _gap_recording(flume, tmp_path, gap, model="sgn", resolution=4.0, epsilon=0.3, depth=0.3):
    from labwave.theory import get_theory
    from labwave.twin.run import run_twin
    from labwave.wavemaker import build_programme, write_drive_file

    programme = build_programme(flume, get_theory("rayleigh").from_epsilon(depth, epsilon), "gm")
    drive = write_drive_file(programme, tmp_path / "drive.csv")
    scene = make_scene(flume, "rayleigh", "gm", depth, epsilon, gap=gap, drive=drive,
                       gauges=[("WG1", 10 * depth), ("WG2", 30 * depth)], tolerance=1.0)
    ds = run_twin(scene, model, progress=False, resolution=resolution, leak=True)
    return ds, drive


def test_leak_estimate_recovers_a_known_gap(flume, tmp_path):
    """A twin-made recording with a 5 mm gap (and 0.1 mm gauge noise): both measures find it within 20 %."""
    from labwave.twin.leak_estimate import estimate_leak

    ds, drive = _gap_recording(flume, tmp_path, 0.005)
    rng = np.random.default_rng(7)
    ds["eta"] = ds["eta"] + 1e-4 * rng.standard_normal(ds["eta"].shape)
    est = estimate_leak(ds, drive, flume, gaps=(0.0, 0.004, 0.008), resolution=4.0)
    assert est["leak_gap_m"] == pytest.approx(0.005, rel=0.2)
    assert est["leak_gap_volume_m"] == pytest.approx(0.005, rel=0.2)
    assert est["leak_gap_amplitude_m"] == pytest.approx(0.005, rel=0.2)
    assert 0 < est["leak_gap_err_m"] < 0.005
    assert 0.0 < est["leak_amplitude_loss"] < 0.1
    # the pulse carries less than the piston displaced
    assert all(r < t for r, t in zip(est["leak_volume_ratio"], est["leak_twin_volume_ratio"]))


def test_potential_leak_keeps_the_volume_and_agrees_with_sgn(short_scene):
    """The same leak in the 2-D potential model (face condition φ_x = Ẋ_p + q/h): the volume closes with the
    leaked volume counted, and the crest lost at 10 d is SGN's within a fifth."""
    from labwave.twin.potential import run_potential
    from labwave.twin.sgn import run_sgn

    gap = dataclasses.replace(short_scene, gap=0.005)
    pot = run_potential(gap, resolution=3.0, progress=False, leak=True)
    pot0 = run_potential(short_scene, resolution=3.0, progress=False)
    assert pot.attrs["leaked_volume"] < 0
    assert abs(pot.attrs["volume_error"]) < 1e-3 * displaced_fraction(gap, pot)
    sgn = run_sgn(gap, resolution=4.0, progress=False, leak=True)
    sgn0 = run_sgn(short_scene, resolution=4.0, progress=False)
    loss_pot = 1.0 - float(pot["eta"][0].max()) / float(pot0["eta"][0].max())
    loss_sgn = 1.0 - float(sgn["eta"][0].max()) / float(sgn0["eta"][0].max())
    assert loss_pot == pytest.approx(loss_sgn, rel=0.2)
    assert pot.attrs["leaked_volume"] == pytest.approx(sgn.attrs["leaked_volume"], rel=0.1)


def test_cli_analyse_with_drive_reports_the_leak(flume, tmp_path, capsys):
    """`labwave analyse RUN.nc --drive drive.csv --json` gains leak_gap_m and leak_gap_err_m."""
    import json

    from labwave.cli import main
    from labwave.gauges.ingest import write_gauge_dataset

    ds, drive = _gap_recording(flume, tmp_path, 0.008)
    run = tmp_path / "run.nc"
    write_gauge_dataset(ds, run)
    capsys.readouterr()
    assert main(["analyse", str(run), "--drive", str(drive), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["leak_gap_m"] == pytest.approx(0.008, rel=0.2)
    assert 0 < out["leak_gap_err_m"] < 0.008
    assert "amplitude_m" in json.dumps(out)          # the analysis itself is still there
