"""SIMPLE gas model: boundaries, fixed bed (Ergun), Newton's third law (seed 3.3)."""

import numpy as np
import pytest

from fvdem.errors import ConvergenceError
from simple_helpers import make_case, model, particles

MU, RHO = 1.8e-5, 1.205


def _empty():
    return particles(np.zeros((0, 2)))


@pytest.mark.parametrize("bcs", [
    {"bottom": ("velocity", (0.0, 0.7)), "top": ("pressure", 10.0)},
    {"bottom": ("flux", 0.7 * 0.05), "top": ("flux", -0.7 * 0.05)},
    {"left": ("velocity", (0.3, 0.0)), "right": ("pressure", 0.0)},
    {"left": ("flux", 0.3 * 0.1), "right": ("flux", -0.3 * 0.1)},
])
def test_uniform_inflow_through_empty_box_stays_uniform(bcs):
    case = make_case((0.05, 0.1), (5, 10), bcs, gravity=(0.0, 0.0))
    p = _empty()
    m = model(case, p)
    for k in range(5):
        m.advance(p, 2e-3, 2e-3 * k)
        assert m.last["residual"] < case.fluid.options.tolerance
    u, v = m.gas.u, m.gas.v
    if "bottom" in bcs:
        np.testing.assert_allclose(v, 0.7, rtol=1e-12)
        np.testing.assert_allclose(u, 0.0, atol=1e-12)
    else:
        np.testing.assert_allclose(u, 0.3, rtol=1e-12)
        np.testing.assert_allclose(v, 0.0, atol=1e-12)
    # no pressure gradient without gravity and without grains
    assert np.ptp(m.pressure) < 1e-3 * RHO * 0.7**2


def test_still_gas_is_hydrostatic():
    case = make_case((0.05, 0.1), (5, 10), {"top": ("pressure", 0.0)})
    p = _empty()
    m = model(case, p)
    m.advance(p, 1e-3, 0.0)
    dp = -np.diff(m.pressure, axis=1) / 0.01
    np.testing.assert_allclose(dp, RHO * 9.81, rtol=1e-9)
    assert np.abs(m.gas.v).max() < 1e-12


def _bed(U, D=0.003, h=0.004, nx=10, ny=20, tol=1e-10):
    pos = np.array([[(i + 0.5) * h, (j + 0.5) * h] for i in range(nx) for j in range(5, 15)])
    case = make_case((nx * h, ny * h), (nx, ny),
                     {"bottom": ("velocity", (0.0, U)), "top": ("pressure", 0.0)},
                     depth=D, mapping="slab", diameter=D, gravity=(0.0, 0.0), tolerance=tol)
    p = particles(pos, radius=D / 2, fixed=True)
    m = model(case, p)
    for k in range(5):
        m.advance(p, 0.01, 0.01 * k)
    return case, p, m


@pytest.mark.parametrize("U", [0.05, 0.5, 2.0])
def test_fixed_bed_pressure_drop_is_ergun(U):
    D, h, nx = 0.003, 0.004, 10
    case, p, m = _bed(U)
    P = m.pressure
    eps = m.void_fraction[:, 5:15].mean()
    # slab mapping, depth = d: 1 - eps = sphere volume / cell volume exactly
    assert 1 - eps == pytest.approx(np.pi * D**3 / 6 / (h * h * D), rel=1e-12)
    grad = (P[:, 7].mean() - P[:, 12].mean()) / (5 * h)   # away from the bed's ends
    ergun = (150 * (1 - eps) ** 2 * MU * U / (eps**3 * D**2)
             + 1.75 * (1 - eps) * RHO * U**2 / (eps**3 * D))
    assert grad == pytest.approx(ergun, rel=0.01)
    # global momentum balance: summed gas force on the grains = dP Lx depth
    F = m.grain_forces(p)
    assert F[:, 1].sum() == pytest.approx(m.pressure_drop() * nx * h * D, rel=1e-6)
    assert abs(F[:, 0].sum()) < 1e-9 * F[:, 1].sum()


def _finite_bed(rows, U, below=4, above=4, gravity=(0.0, 0.0), nx=4, D=0.004, axis=1):
    """A fixed square bed of ``rows`` x ``nx`` grains, one per cell (slab mapping, depth
    = d: eps = 1 - pi/6), ``below``/``above`` empty cell rows, inflow U at the bottom
    (``axis = 0``: the same turned on its side, inflow at the left)."""
    ny = below + rows + above
    pos = np.array([[(i + 0.5) * D, (j + 0.5) * D] for i in range(nx)
                    for j in range(below, below + rows)])
    size, cells = (nx * D, ny * D), (nx, ny)
    bcs = {"bottom": ("velocity", (0.0, U)), "top": ("pressure", 3.0)}
    if axis == 0:
        pos, size, cells = pos[:, ::-1].copy(), size[::-1], cells[::-1]
        bcs = {"left": ("velocity", (U, 0.0)), "right": ("pressure", 3.0)}
    case = make_case(size, cells, bcs, depth=D, mapping="slab", diameter=D, gravity=gravity,
                     tolerance=1e-11, max_iterations=400)
    p = particles(pos, radius=D / 2, fixed=True)
    m = model(case, p)
    for k in range(6):
        m.advance(p, 0.01, 0.01 * k)
    eps = m.void_fraction.T[:, below:below + rows] if axis == 0 else \
        m.void_fraction[:, below:below + rows]
    assert 1 - eps.mean() == pytest.approx(np.pi / 6, rel=1e-12)
    e = eps.mean()
    ergun = (150 * (1 - e) ** 2 * MU * U / (e**3 * D**2)
             + 1.75 * (1 - e) * RHO * U**2 / (e**3 * D))                # Pa/m
    return m, p, ergun, nx * D * D                                     # area lx D


@pytest.mark.parametrize("axis", [0, 1])
@pytest.mark.parametrize("U", [0.05, 2.0])
def test_bed_of_separate_rows_carries_ergun_on_every_row(U, axis):
    """Five single rows of grains with a clear cell row between each (every row an edge
    row): the total force is 5 rows of Ergun to 1e-6, along x and along y. Before issue
    11.4 it was 0.38 (U = 0.05 m/s) and 0.28 (U = 2 m/s) of it."""
    D, nx = 0.004, 4
    rows = [4, 6, 8, 10, 12]
    pos = np.array([[(i + 0.5) * D, (j + 0.5) * D] for i in range(nx) for j in rows])
    size, cells = (nx * D, 17 * D), (nx, 17)
    bcs = {"bottom": ("velocity", (0.0, U)), "top": ("pressure", 0.0)}
    if axis == 0:
        pos, size, cells = pos[:, ::-1].copy(), size[::-1], cells[::-1]
        bcs = {"left": ("velocity", (U, 0.0)), "right": ("pressure", 0.0)}
    case = make_case(size, cells, bcs, depth=D, mapping="slab", diameter=D,
                     gravity=(0.0, 0.0), tolerance=1e-11, max_iterations=400)
    p = particles(pos, radius=D / 2, fixed=True)
    m = model(case, p)
    for k in range(6):
        m.advance(p, 0.01, 0.01 * k)
    e = 1 - np.pi / 6
    ergun = (150 * (1 - e) ** 2 * MU * U / (e**3 * D**2)
             + 1.75 * (1 - e) * RHO * U**2 / (e**3 * D))
    F = m.grain_forces(p)[:, axis].sum()
    assert F == pytest.approx(ergun * 5 * D * nx * D * D, rel=1e-6)


@pytest.mark.parametrize("U", [0.05, 2.0])   # rho U d / mu = 13 (viscous) and 535 (inertial)
@pytest.mark.parametrize("rows", [5, 10, 20, 40])
def test_finite_bed_force_is_ergun_times_bed_volume(rows, U):
    """Issue 11.4: the total gas force on a fixed bed of N rows in clear gas is Ergun's
    pressure gradient x the bed volume at the model's own void fraction (the issue asks
    0.5 %; the exchange is exact: the edge cells see their own interstitial velocity and
    carry their own drag and pressure gradient, and the gas's entry and exit momentum
    changes cancel). Before the fix the bed was 0.625 (U = 0.05) / 0.75 (U = 2) rows
    short: 12.5 / 15 % at 5 rows. The interior gradient, Newton's third law and the
    plenum-to-plenum pressure drop hold as before; along x as along y."""
    D = 0.004
    for axis in ((0, 1) if rows == 5 else (1,)):
        m, p, ergun, area = _finite_bed(rows, U, axis=axis)
        F = m.grain_forces(p)
        assert F[:, axis].sum() == pytest.approx(ergun * rows * D * area, rel=1e-6)
        P = m.pressure if axis == 1 else m.pressure.T
        mid = 4 + rows // 2
        grad = (P[:, mid - 1].mean() - P[:, mid + 1].mean()) / (2 * D)
        assert grad == pytest.approx(ergun, rel=1e-9)
        src = m.gas_source
        for ax in (0, 1):
            assert abs(F[:, ax].sum() + src[ax].sum()) < 1e-13 * np.abs(F).sum()
        assert m.pressure_drop() * area == pytest.approx(F[:, axis].sum(), rel=1e-6)
        # the rows inside carry the same force; the gas accelerating into the bed pushes
        # the first row, its deceleration out of it pulls the last row back by as much
        row = F[:, axis].reshape(4, rows).mean(axis=0)
        np.testing.assert_allclose(row[1:-1], row[rows // 2], rtol=1e-7)
        assert 0.5 * (row[0] + row[-1]) == pytest.approx(row[rows // 2], rel=1e-7)


@pytest.mark.parametrize("U", [0.05, 2.0])
def test_pressure_drop_of_a_bed_on_the_inlet_is_its_force_plus_the_gas_weight(U):
    """Issue 11.5: ``pressure_drop`` is the drop between the plenums below and above the
    domain (the gas entering the bed at U/eps carries rho U^2 (1/eps - 1) more momentum),
    so that in steady flow drop x area = the gas force on the grains (buoyancy included)
    + the weight of the gas, to the upwind convection's accuracy (measured 2e-4 and
    8e-4 of it; the bottom cell row alone missed the inflow momentum flux)."""
    m, p, _, area = _finite_bed(10, U, below=0, gravity=(0.0, -9.81))
    F = m.grain_forces(p)[:, 1].sum()
    g = m.grid
    gas_weight = RHO * 9.81 * (g.lx * g.ly * 0.004 - p.volume.sum())
    assert m.pressure_drop() * area == pytest.approx(F + gas_weight, rel=1e-3)
    row = (m.pressure[:, 0].mean() - 3.0) * area
    assert abs(row / (F + gas_weight) - 1) > 0.02   # the old definition, for contrast


def test_newton_third_law_to_round_off():
    rng = np.random.default_rng(4)
    n = 60
    pos = rng.uniform([0.004, 0.004], [0.056, 0.076], (n, 2))
    pos[:3] = [[0.0, 0.0], [0.06, 0.04], [0.03, 0.08]]       # corner and walls
    vel = rng.normal(0, 0.3, (n, 2))
    case = make_case((0.06, 0.08), (6, 8), {"bottom": ("velocity", (0.05, 0.4)),
                                            "top": ("pressure", 0.0)})
    p = particles(pos, vel=vel)
    p.fixed[:5] = True
    m = model(case, p)
    for k in range(3):
        p.position[~p.fixed] += 1e-3 * p.velocity[~p.fixed]
        m.advance(p, 1e-3, 1e-3 * k)
    F = m.grain_forces(p)
    sx, sy = m.gas_source
    scale = np.abs(F).sum()
    assert scale > 0
    assert abs(F[:, 0].sum() + sx.sum()) < 1e-13 * scale
    assert abs(F[:, 1].sum() + sy.sum()) < 1e-13 * scale
    # gas force on fixed grains is computed too
    assert np.all(np.abs(F[:5]).sum(axis=1) > 0)


def test_convergence_error_is_clear():
    case = make_case((0.05, 0.1), (5, 10), {"bottom": ("velocity", (0.0, 1.0)),
                                            "top": ("pressure", 0.0)},
                     max_iterations=2, tolerance=1e-12, relax_pressure=0.1)
    p = _empty()
    m = model(case, p)
    with pytest.raises(ConvergenceError, match=r"t = 0.25 s.*residual.*smaller"):
        m.advance(p, 1e-3, 0.25)


@pytest.mark.parametrize("coupling", ["cell", "smoothed", "viscous-smoothed"])
def test_restart_is_bit_for_bit(coupling):
    from fvdem.models.simple.options import CouplingOptions
    rng = np.random.default_rng(8)
    pos = rng.uniform([0.005, 0.005], [0.045, 0.05], (30, 2))
    vel = rng.normal(0, 0.2, (30, 2))
    opts = ({} if coupling == "cell" else
            {"coupling": CouplingOptions("smoothed", 0.012, "undisturbed")})
    if coupling.startswith("viscous"):  # the viscous self-induced estimate's table
        opts["viscous"] = True
    case = make_case((0.05, 0.1), (5, 10), {"bottom": ("velocity", (0.0, 1.0)),
                                            "top": ("pressure", 0.0)}, **opts)
    a = particles(pos, vel=vel)
    m1 = model(case, a)
    for k in range(3):
        a.position += 1e-3 * a.velocity
        m1.advance(a, 1e-3, 1e-3 * k)
    st = {k: np.array(v, copy=True) for k, v in m1.state().items()}
    b = particles(a.position.copy(), vel=a.velocity.copy())
    m2 = model(case, b)
    m2.set_state(st)
    for k in range(3, 5):
        for p, m in ((a, m1), (b, m2)):
            p.position += 1e-3 * p.velocity
            m.advance(p, 1e-3, 1e-3 * k)
    assert np.array_equal(m1.pressure, m2.pressure)
    assert np.array_equal(m1.grain_forces(a), m2.grain_forces(b))


def test_validate_reports_unsupported_setups():
    from fvdem.models.simple import SimpleFluid

    case = make_case((0.05, 0.1), (1, 10), {"left": ("periodic", None),
                                            "right": ("periodic", None)})
    problems = []
    SimpleFluid.validate(case, problems)
    assert len(problems) == 3
    assert any("at least 2 cells" in p for p in problems)
    assert sum("periodic is not supported" in p for p in problems) == 2


@pytest.mark.parametrize("algorithm", ["simple", "simplec", "piso"])
def test_face_flux_conserves_mass_in_steady_flow(algorithm):
    """Steady flow through a fixed bed: the net face flux of every cell vanishes to the
    solver tolerance, every row of y-faces carries the inflow, and the three algorithms
    reach the same steady state (``face_flux()``: eps v on the faces)."""
    U, h, nx = 0.5, 0.004, 10
    pos = np.array([[(i + 0.5) * h, (j + 0.5) * h] for i in range(nx) for j in range(5, 15)])
    def bed_case(alg):
        return make_case((nx * h, 20 * h), (nx, 20),
                         {"bottom": ("velocity", (0.0, U)), "top": ("pressure", 0.0)},
                         depth=0.003, mapping="slab", diameter=0.003, gravity=(0.0, 0.0),
                         tolerance=1e-10, algorithm=alg)

    p = particles(pos, radius=0.0015, fixed=True)
    m = model(bed_case(algorithm), p)
    for k in range(5):
        m.advance(p, 0.01, 0.01 * k)
    qx, qy = m.face_flux()
    g = m.grid
    net = (qx[1:] - qx[:-1]) * g.dy + (qy[:, 1:] - qy[:, :-1]) * g.dx  # m^2/s per cell
    assert np.abs(net).max() < 1e-9 * U * g.lx
    np.testing.assert_allclose(qy.sum(axis=0) * g.dx, U * g.lx, rtol=1e-9)
    np.testing.assert_allclose(qx[[0, -1]], 0.0, atol=1e-15)
    ref = model(bed_case("simple"), p)   # SIMPLE to the same tolerance
    for k in range(5):
        ref.advance(p, 0.01, 0.01 * k)
    np.testing.assert_allclose(m.pressure, ref.pressure, rtol=0,
                               atol=1e-6 * np.ptp(ref.pressure))


def test_non_finite_state_stops_at_once_with_the_time():
    """Issue 12: a NaN residual ends the step in its first outer iteration with a
    ConvergenceError naming the time and what to change (it used to iterate 100 times)."""
    case = make_case((0.05, 0.1), (5, 10), {"bottom": ("velocity", (0.0, 1.0)),
                                            "top": ("pressure", 0.0)})
    p = _empty()
    m = model(case, p)
    m.advance(p, 1e-3, 0.0)
    m.gas.P[2, 3] = np.nan
    n0 = m.gas.mom[0].solver.solves
    with pytest.raises(ConvergenceError, match=r"t = 0.125 s.*(not finite|non-finite).*smaller"):
        m.advance(p, 1e-3, 0.125)
    assert m.gas.mom[0].solver.solves - n0 == 1  # stopped in the first outer iteration


@pytest.mark.parametrize("solver", ["direct", "amg", "cg"])
def test_pressure_solvers_agree(solver):
    """Every pressure-correction solver gives the same gas step (to the tolerances)."""
    rng = np.random.default_rng(3)
    pos = rng.uniform([0.005, 0.005], [0.045, 0.06], (40, 2))
    case = make_case((0.05, 0.1), (5, 10), {"bottom": ("velocity", (0.0, 0.5)),
                                            "top": ("pressure", 0.0)},
                     pressure_solver=solver, tolerance=1e-9, pressure_tol=1e-8)
    out = []
    for s in ("direct", solver):
        case.fluid.options.pressure_solver = s
        a = particles(pos, vel=np.tile([0.0, -0.2], (40, 1)))
        m = model(case, a)
        assert m.gas.psolver.method_for(m.grid.ncells) == s
        for k in range(3):
            m.advance(a, 1e-3, 1e-3 * k)
        out.append(m.pressure.copy())
    np.testing.assert_allclose(out[1], out[0], rtol=1e-6, atol=1e-6 * np.ptp(out[0]))
