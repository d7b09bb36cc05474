"""WCSPH kernels against numpy reference paths and analytic properties."""

import math

import numpy as np
import pytest

from labwave.twin.sph import forces as fo
from labwave.twin.sph import integrate as itg
from labwave.twin.sph import neighbours as nb
from labwave.twin.sph import reference as ref
from labwave.twin.sph.geometry import tank_layout
from labwave.twin.sph.kernels import (GAMMA, tait_density, tait_density_np, tait_pressure,
                                      tait_pressure_np, w_grad_factor, w_grad_factor_np,
                                      w_value, w_value_np, wendland_alpha)
from labwave.twin.sph._jit import prepare_runtime
from labwave.twin.sph.solver import Simulation, SPHOptions


@pytest.fixture(autouse=True, scope="module")
def _sph_runtime():
    """These tests call the kernels directly, not through a Simulation: prepare the process as a run does."""
    prepare_runtime()


def test_wendland_normalised_and_gradient_is_derivative():
    h = 0.013
    r = np.linspace(0.0, 2.2 * h, 20001)
    w = w_value_np(r, h)
    # ∫ W dA = ∫ 2π r W dr = 1 in 2-D
    assert np.trapezoid(2 * np.pi * r * w, r) == pytest.approx(1.0, abs=1e-6)
    assert np.all(w[r >= 2 * h] == 0)
    # ∇W = F r: F r must be dW/dr (central differences)
    dw = np.gradient(w, r)
    inner = (r > 0.05 * h) & (r < 1.95 * h)
    assert np.allclose(w_grad_factor_np(r, h)[inner] * r[inner], dw[inner], rtol=1e-3, atol=1e-3 * abs(dw).max())
    # numba scalar versions equal the numpy ones
    ad = wendland_alpha(h)
    for rr in (0.0, 0.3 * h, h, 1.7 * h, 2.0 * h, 2.5 * h):
        assert w_value(rr, h, ad) == pytest.approx(float(w_value_np(rr, h)), rel=1e-14, abs=1e-300)
        assert w_grad_factor(rr, h, ad) == pytest.approx(float(w_grad_factor_np(rr, h)), rel=1e-14, abs=1e-300)


def test_tait_equation_of_state_round_trip():
    rho0, c = 1000.0, 17.0
    b = rho0 * c * c / GAMMA
    rho = np.linspace(950.0, 1050.0, 11)
    p = tait_pressure_np(rho, rho0, c)
    assert tait_pressure(1000.0, rho0, b) == 0.0
    # eq. 22 by hand, and the numba version
    assert np.allclose(p, rho0 * c ** 2 / 7 * ((rho / rho0) ** 7 - 1))
    assert all(tait_pressure(r, rho0, b) == pytest.approx(pp, rel=1e-12, abs=1e-9) for r, pp in zip(rho, p))
    assert np.allclose(tait_density_np(p, rho0, c), rho)
    assert all(tait_density(pp, rho0, b) == pytest.approx(r, rel=1e-12) for r, pp in zip(rho, p))
    # small compressions: dp/dρ = c²
    assert (tait_pressure(1000.001, rho0, b) / 0.001) == pytest.approx(c * c, rel=1e-4)


def _grid_for(x, y, radius, reach):
    cell = radius / reach
    x0, y0 = x.min() - radius, y.min() - radius
    ncx = int(math.ceil((x.max() + radius - x0) / cell))
    ncy = int(math.ceil((y.max() + radius - y0) / cell))
    return fo.Grid(x0=x0, y0=y0, inv_cell=1.0 / cell, ncx=ncx, ncy=ncy, reach=reach)


@pytest.mark.parametrize("reach", [1, 2])
def test_cell_list_finds_exactly_the_brute_force_neighbours(reach):
    rng = np.random.default_rng(1)
    x = rng.uniform(0, 0.5, 700)
    y = rng.uniform(0, 0.2, 700)
    radius = 0.03
    g = _grid_for(x, y, radius, reach)
    cell = np.zeros(x.size, dtype=np.int64)
    assert nb.bin_particles(x, y, g.x0, g.y0, g.inv_cell, g.ncx, g.ncy, cell) == -1
    cell_start = np.zeros(g.ncx * g.ncy + 1, dtype=np.int64)
    order = np.zeros(x.size, dtype=np.int64)
    nb.counting_sort(cell, g.ncx * g.ncy, cell_start, order)
    assert np.array_equal(order, np.argsort(cell, kind="stable"))       # stable counting sort
    xs, ys, cs = x[order], y[order], cell[order]
    counts = np.zeros(x.size, dtype=np.int64)
    cand = np.zeros(x.size, dtype=np.int64)
    nb.count_pairs(xs, ys, cs, cell_start, g.ncx, g.ncy, g.reach, radius, counts, cand)
    a, _ = nb.neighbour_pairs_np(xs, ys, radius)
    assert np.array_equal(counts, np.bincount(a, minlength=x.size))
    # candidates per neighbour: 36/4π ≈ 2.9 for one cell per radius, 25/4π ≈ 2.0 for two
    assert cand.sum() / counts.sum() < (3.3 if reach == 1 else 2.4)


def test_particle_outside_the_grid_is_reported():
    x = np.array([0.1, 0.2, 5.0])
    y = np.array([0.1, 0.1, 0.1])
    cell = np.zeros(3, dtype=np.int64)
    assert nb.bin_particles(x, y, 0.0, 0.0, 10.0, 5, 5, cell) == 2
    assert nb.bin_particles(x, np.array([0.1, np.nan, 0.1]), 0.0, 0.0, 10.0, 50, 5, cell) == 1


def _sorted_perturbed_tank(seed=0, piston=False, wall_slip=False, wall_own_velocity=True):
    """A few hundred particles of a small tank, jittered and sorted by cell (the cell path's
    row-major sort), with random velocities and densities."""
    lay = tank_layout(0.2, 0.1, 8, wall_height=0.15, c_s=10.0)
    sim = Simulation(lay, SPHOptions(c1=1, viscosity=1e-3, wall_slip=wall_slip,
                                     wall_own_velocity=wall_own_velocity, pairs="cells"), c_s=10.0)
    rng = np.random.default_rng(seed)
    S, kind, w = sim.S, sim.kind, sim.work
    fl = kind == fo.FLUID
    if piston:
        kind[(kind == fo.WALL) & (S[itg.X] < 0)] = fo.PISTON
    S[itg.X, fl] += rng.uniform(-0.2, 0.2, fl.sum()) * lay.dp
    S[itg.Y, fl] += rng.uniform(-0.2, 0.2, fl.sum()) * lay.dp
    assert itg.sort_by_cell(S, kind, w["buf"], w["kbuf"], w["cell"], w["cell_start"], w["order"], sim.grid) == -1
    S[:] = w["buf"]          # the sort writes the reordered state to buf
    fl = kind == fo.FLUID
    n = S.shape[1]
    ux = np.where(fl, rng.normal(0, 0.1, n), 0.0)
    uy = np.where(fl, rng.normal(0, 0.1, n), 0.0)
    rh = S[itg.RHO] * (1 + np.where(fl, rng.normal(0, 2e-3, n), 0.0))
    p = tait_pressure_np(rh, 1000.0, 10.0)
    return sim, ux, uy, rh, p


@pytest.mark.parametrize("piston, wall_slip, own", [(False, False, True), (True, False, True), (True, True, True),
                                                    (True, True, False)])
def test_pair_loops_match_the_numpy_reference(piston, wall_slip, own):
    sim, ux, uy, rh, p = _sorted_perturbed_tank(piston=piston, wall_slip=wall_slip, wall_own_velocity=own)
    S, kind, ph, w = sim.S, sim.kind, sim.phys, sim.work
    assert np.all(np.diff(w["cell"]) >= 0)
    x, y, mass = S[itg.X].copy(), S[itg.Y].copy(), S[itg.MASS].copy()
    pu, pa = 0.3, -1.2
    ref_ux, ref_uy, ref_rh, ref_p, ref_gx, ref_gy = ref.wall_and_gradient_np(
        x, y, ux, uy, rh, p, mass, kind, ph, pu, pa)
    gx, gy = np.zeros_like(x), np.zeros_like(x)
    nux, nuy, nrh, np_ = ux.copy(), uy.copy(), rh.copy(), p.copy()
    pr, vol = p / rh ** 2, mass / rh          # fluid entries as _predict makes them
    fo.wall_and_gradient_pass(x, y, nux, nuy, nrh, np_, pr, vol, mass, kind, w["cell"], w["cell_start"],
                              sim.grid, ph, pu, pa, True, gx, gy)
    assert np.allclose(pr, np_ / nrh ** 2) and np.allclose(vol, mass / nrh)
    for a, b in ((nux, ref_ux), (nuy, ref_uy), (nrh, ref_rh), (np_, ref_p), (gx, ref_gx), (gy, ref_gy)):
        assert np.allclose(a, b, rtol=1e-10, atol=1e-10 * (np.abs(b).max() + 1e-30))
    assert np.any(gx != 0) and np.any(np_[kind != fo.FLUID] > 0)
    ax, ay, dr, gnx, gny = (np.zeros_like(x) for _ in range(5))
    fo.fluid_pass(x, y, nux, nuy, nrh, pr, vol, kind, w["cell"], w["cell_start"], sim.grid, ph,
                  gx, gy, ax, ay, dr, gnx, gny, pu)
    rax, ray, rdr = ref.fluid_derivatives_np(x, y, nux, nuy, nrh, np_, mass, kind, ph, gx, gy, pu)
    for a, b in ((ax, rax), (ay, ray), (dr, rdr)):
        assert np.allclose(a, b, rtol=1e-9, atol=1e-9 * np.abs(b).max())
    # the gradient the fluid pass makes for the next step (lagged C1 = 1) is the same one
    fl = kind == fo.FLUID
    assert np.allclose(gnx[fl], ref_gx[fl], rtol=1e-9, atol=1e-9 * np.abs(ref_gx).max())
    assert np.allclose(gny[fl], ref_gy[fl], rtol=1e-9, atol=1e-9 * np.abs(ref_gy).max())


def test_lattice_kernel_sums_are_consistent():
    """On the initial lattice Σ V W ≈ 1 and Σ V ∇W ≈ 0 in the bulk (h = 1.5 λ)."""
    lay = tank_layout(0.4, 0.2, 16)
    x, y = lay.S[itg.X], lay.S[itg.Y]
    V = lay.S[itg.MASS] / lay.S[itg.RHO]
    h = 1.5 * lay.dp
    a = np.argmin(np.hypot(x - 0.2, y - 0.1))
    r = np.hypot(x[a] - x, y[a] - y)
    assert (V * w_value_np(r, h)).sum() == pytest.approx(1.0, abs=1e-2)   # 1.005 on the lattice
    gx = (V * w_grad_factor_np(r, h) * (x[a] - x)).sum()
    assert abs(gx) < 1e-9 / lay.dp
    assert 24 <= np.count_nonzero((r < 2 * h) & (r > 0)) <= 30   # ~28 neighbours at h = 1.5 λ


def test_numba_cache_is_dropped_when_any_source_changes(tmp_path):
    """numba does not notice that a kernel called from a cached kernel changed; _jit does."""
    from labwave.twin.sph._jit import purge_stale_cache

    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "b.py").write_text("y = 2\n")
    cache = tmp_path / "__pycache__"
    cache.mkdir()

    def fake_cache():
        for name in ("a.advance-1.py311.nbi", "a.advance-1.py311.1.nbc"):
            (cache / name).write_bytes(b"old machine code")

    fake_cache()
    assert purge_stale_cache(tmp_path)                    # no stamp yet: dropped, stamp written
    assert not list(cache.glob("*.nb?"))
    fake_cache()
    assert not purge_stale_cache(tmp_path)                # nothing changed: kept
    assert len(list(cache.glob("*.nb?"))) == 2
    (tmp_path / "b.py").write_text("y = 3\n")             # the *other* module changed
    assert purge_stale_cache(tmp_path)
    assert not list(cache.glob("*.nb?"))


@pytest.mark.parametrize("guard", [True, False])
def test_wall_guard_mirrors_a_particle_that_crosses_a_fixed_face(guard):
    """A fluid particle that one step would carry through the bed face (y = 0) or the far wall's
    face comes back mirrored, moving away from the wall; with the guard off it crosses."""
    lay = tank_layout(0.2, 0.1, 8, wall_height=0.15, c_s=10.0)
    sim = Simulation(lay, SPHOptions(wall_guard=guard), c_s=10.0)
    S, kind, ph = sim.S.copy(), sim.kind, sim.phys
    Wk = np.zeros((itg.NWORK, S.shape[1]))                 # the cell path's work rows (new derivatives 0)
    fl = np.flatnonzero(kind == fo.FLUID)
    low, right = fl[np.argmin(S[itg.Y, fl])], fl[np.argmax(S[itg.X, fl])]
    dt = 1e-3
    S[itg.VX, fl] = 0.0
    S[itg.VY, fl] = 0.0
    y_low, x_right = S[itg.Y, low], S[itg.X, right]
    # speeds that take them 0.002 m past the face in half a step (the drift after the kick)
    S[itg.VY, low] = -(y_low + 0.002) / (0.5 * dt)
    S[itg.VX, right] = (lay.faces[1] - x_right + 0.002) / (0.5 * dt)
    itg._kick_drift(S, kind, Wk, dt, 0.0, 0.0, ph.piston_y0, ph.piston_thickness,
                    (ph.face_x_lo, ph.face_x_hi, ph.face_y_lo))
    if guard:
        assert S[itg.Y, low] == pytest.approx(0.002) and S[itg.VY, low] > 0
        assert S[itg.X, right] == pytest.approx(lay.faces[1] - 0.002) and S[itg.VX, right] < 0
    else:
        assert S[itg.Y, low] == pytest.approx(-0.002) and S[itg.X, right] == pytest.approx(lay.faces[1] + 0.002)


# ---- Verlet lists, each fluid pair once (pairs = "list") -------------------------------
def _listed_tank(seed=0, piston=True, **options):
    """The perturbed tank of :func:`_sorted_perturbed_tank`, sorted column-major and listed."""
    from labwave.twin.sph import pairlist as pl

    lay = tank_layout(0.2, 0.1, 8, wall_height=0.15, c_s=10.0)
    sim = Simulation(lay, SPHOptions(c1=1, viscosity=1e-3, pairs="list", **options), c_s=10.0)
    rng = np.random.default_rng(seed)
    S, kind, w, g = sim.S, sim.kind, sim.work, sim.list_grid
    fl = kind == fo.FLUID
    if piston:
        kind[(kind == fo.WALL) & (S[itg.X] < 0)] = fo.PISTON
    S[itg.X, fl] += rng.uniform(-0.2, 0.2, fl.sum()) * lay.dp
    S[itg.Y, fl] += rng.uniform(-0.2, 0.2, fl.sum()) * lay.dp
    assert pl.bin_columns(S[itg.X], S[itg.Y], g.x0, g.y0, g.inv_cell, g.ncx, g.ncy, w["cell"]) == -1
    pl.sort_in_place(S, kind, w["kbuf"], w["row"], w["cell"], w["cell_start"], w["order"], g.ncx, g.ncy)
    pl.strip_starts(w["cell_start"], g.ncx, g.ncy, g.reach, w["strips"])
    w["nl"] = pl.build_list(S[itg.X], S[itg.Y], kind, w["cell"], w["cell_start"], g.ncx, g.ncy, g.reach,
                            2 * sim.h + sim.skin, w["start"], w["split"], w["nl"])
    fl = kind == fo.FLUID
    n = S.shape[1]
    ux = np.where(fl, rng.normal(0, 0.1, n), 0.0)
    uy = np.where(fl, rng.normal(0, 0.1, n), 0.0)
    rh = S[itg.RHO] * (1 + np.where(fl, rng.normal(0, 2e-3, n), 0.0))
    return sim, ux, uy, rh, tait_pressure_np(rh, 1000.0, 10.0)


def test_verlet_list_holds_each_pair_within_its_radius_once_and_race_free():
    """Brute force: the list holds every pair closer than 2h + skin that has a fluid particle, once
    (fluid–fluid on the lower index; a fluid–wall pair on both sides), no other; a fluid pair's
    higher index lies in the same strip of columns or the next (what the two colours rely on)."""
    from labwave.twin.sph import pairlist as pl

    sim, *_ = _listed_tank()
    S, kind, w = sim.S, sim.kind, sim.work
    x, y = S[itg.X], S[itg.Y]
    assert np.all(np.diff(w["cell"]) >= 0)                       # sorted column-major
    rc = 2 * sim.h + sim.skin
    d = np.hypot(x[:, None] - x[None, :], y[:, None] - y[None, :])
    fl = kind == fo.FLUID
    close = (d < rc) & ~np.eye(x.size, dtype=bool) & (fl[:, None] | fl[None, :])
    want = {(a, j) for a, j in zip(*np.nonzero(close)) if a < j}
    pairs, ordered = pl.list_pairs_np(x, y, kind, w["start"], w["split"], w["nl"])
    assert ordered and pairs == want
    # fluid–wall pairs are in both lists, fluid–fluid pairs in one: entries = 2·(pairs) − fluid pairs
    n_ff = sum(1 for a, j in want if fl[a] and fl[j])
    assert w["start"][-1] == 2 * len(want) - n_ff
    strip = np.searchsorted(w["strips"], np.arange(x.size), side="right") - 1
    for a in np.flatnonzero(fl):
        js = w["nl"][w["start"][a]:w["split"][a]]
        assert np.all((strip[js] == strip[a]) | (strip[js] == strip[a] + 1))


@pytest.mark.parametrize("wall_slip, own", [(False, True), (True, True), (True, False)])
def test_list_pair_loops_match_the_numpy_reference(wall_slip, own):
    """The Verlet-list kernels (each fluid pair once, fused multiply-adds) against the dense numpy
    reference: walls, the density gradient, and the fluid derivatives with the next gradient."""
    from labwave.twin.sph import pairforces as pf

    sim, ux, uy, rh, p = _listed_tank(wall_slip=wall_slip, wall_own_velocity=own)
    S, kind, ph, w = sim.S, sim.kind, sim.phys, sim.work
    x, y, mass = S[itg.X].copy(), S[itg.Y].copy(), S[itg.MASS].copy()
    pu, pa = 0.3, -1.2
    ref_ux, ref_uy, ref_rh, ref_p, ref_gx, ref_gy = ref.wall_and_gradient_np(
        x, y, ux, uy, rh, p, mass, kind, ph, pu, pa)
    np_ = p.copy()
    P = np.zeros((x.size, pf.NPACK))                 # the packed values the list loops read
    for col, v in ((pf.P_X, x), (pf.P_Y, y), (pf.P_UX, ux), (pf.P_UY, uy), (pf.P_RH, rh),
                   (pf.P_PR, p / rh ** 2), (pf.P_V, mass / rh)):
        P[:, col] = v
    pf.wall_pass_list(P, np_, mass, kind, w["start"], w["nl"], ph, pu, pa)
    nux, nuy, nrh = P[:, pf.P_UX].copy(), P[:, pf.P_UY].copy(), P[:, pf.P_RH].copy()
    assert np.array_equal(P[:, pf.P_PR], np_ / nrh ** 2) and np.array_equal(P[:, pf.P_V], mass / nrh)
    pf.gradient_pass_list(P, kind, w["start"], w["split"], w["nl"], w["strips"], ph, w["A"])
    gx, gy = P[:, pf.P_GX].copy(), P[:, pf.P_GY].copy()
    for a, b in ((nux, ref_ux), (nuy, ref_uy), (nrh, ref_rh), (np_, ref_p), (gx, ref_gx), (gy, ref_gy)):
        assert np.allclose(a, b, rtol=1e-10, atol=1e-10 * (np.abs(b).max() + 1e-30))
    assert np.any(gx != 0) and np.any(np_[kind == fo.PISTON] > 0)
    A = w["A"]
    pf.fluid_pass_list(P, kind, w["start"], w["split"], w["nl"], w["strips"], ph, A, pu)
    ax, ay, dr, gnx, gny = (A[:, c] for c in (pf.A_AX, pf.A_AY, pf.A_DR, pf.A_GX, pf.A_GY))
    rax, ray, rdr = ref.fluid_derivatives_np(x, y, nux, nuy, nrh, np_, mass, kind, ph, gx, gy, pu)
    for a, b in ((ax, rax), (ay, ray), (dr, rdr)):
        assert np.allclose(a, b, rtol=1e-9, atol=1e-9 * np.abs(b).max())
    fl = kind == fo.FLUID
    assert np.allclose(gnx[fl], ref_gx[fl], rtol=1e-9, atol=1e-9 * np.abs(ref_gx).max())
    assert np.allclose(gny[fl], ref_gy[fl], rtol=1e-9, atol=1e-9 * np.abs(ref_gy).max())


def test_verlet_list_is_rebuilt_before_a_pair_can_escape_it():
    """A tank stirred hard (speeds of 1 m/s, λ = 12.5 mm): over 60 steps the list is rebuilt
    (more than twice); after the last step a particle is at most a little more than half the skin
    from where the list was built (the check runs before each step's pair loops), and every pair
    closer than 2h + skin − 2·(largest displacement), which is ≥ 2h at every check, is in the list."""
    from labwave.twin.sph import pairlist as pl

    lay = tank_layout(0.2, 0.1, 8, wall_height=0.15, c_s=20.0)
    sim = Simulation(lay, SPHOptions(pairs="list", skin=0.3, dt=2e-4), c_s=20.0)
    rng = np.random.default_rng(3)
    fl = sim.kind == fo.FLUID
    sim.S[itg.VX, fl] = rng.normal(0, 1.0, fl.sum())
    sim.S[itg.VY, fl] = rng.normal(0, 1.0, fl.sum())
    sim.advance_to(60 * 2e-4)
    assert sim.list_builds >= 3
    S, kind, w = sim.S, sim.kind, sim.work
    x, y = S[itg.X], S[itg.Y]
    d = np.hypot(x[:, None] - x[None, :], y[:, None] - y[None, :])
    fl = kind == fo.FLUID
    moved = np.max(np.hypot(x - w["ref"][0], y - w["ref"][1])[fl | (kind == fo.PISTON)])
    assert moved < 0.5 * sim.skin + 2.5 * 2e-4 * 4.0        # one step's drift past the check, at most
    cover = 2 * sim.h + sim.skin - 2 * moved
    close = (d < cover) & ~np.eye(x.size, dtype=bool) & (fl[:, None] | fl[None, :])
    pairs, _ = pl.list_pairs_np(x, y, kind, w["start"], w["split"], w["nl"])
    assert {(a, j) for a, j in zip(*np.nonzero(close)) if a < j} <= pairs


@pytest.mark.parametrize("bad", [None, ("density", "nan"), ("nan", "density")])
def test_checks_in_the_kick_region_report_what_the_serial_check_does(bad):
    """Step 7 of the list path runs inside the kick's parallel region (reductions over the threads):
    on the state it leaves, the serial ``_check`` gives the same status, first bad particle and
    largest |v| and |a|. ``bad``: what is planted at a lower and a higher fluid index."""
    from labwave.twin.sph import pairforces as pf

    sim, *_ = _listed_tank()
    S, kind = sim.S.copy(), sim.kind
    fl = np.flatnonzero(kind == fo.FLUID)
    rng = np.random.default_rng(3)
    A = np.zeros((S.shape[1], pf.NACC))
    A[fl, pf.A_AX] = rng.normal(0.0, 1.0, fl.size)
    A[fl, pf.A_AY] = rng.normal(0.0, 1.0, fl.size)
    if bad is not None:
        for what, i in zip(bad, (fl[fl.size // 3], fl[2 * fl.size // 3])):
            if what == "nan":
                S[itg.VX, i] = np.nan
            else:
                S[itg.RHO, i] = 2.0 * sim.rho0
    faces = (-math.inf, math.inf, -math.inf)
    fused = itg._finish_kick_drift_check(S, kind, A, 0.0, -9.81, 1e-4, 0.0, 0.0, sim.phys.piston_y0,
                                         sim.phys.piston_thickness, faces, sim.rho_lo, sim.rho_hi)
    serial = itg._check(S, kind, sim.rho_lo, sim.rho_hi)
    assert fused[:2] == serial[:2]
    assert fused[2:] == pytest.approx(serial[2:], rel=0, abs=0)
    if bad is None:
        assert fused[0] == itg.OK and fused[2] > 0 and fused[3] > 9.0
    else:
        assert fused[0] == (itg.NAN if bad[0] == "nan" else itg.DENSITY) and fused[1] == fl[fl.size // 3]
