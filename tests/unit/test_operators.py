"""Operators of fvdem.grid.operators against mathematics: exactness, symmetry, null space, order."""

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from fvdem.grid.mesh import StaggeredGrid
from fvdem.grid.operators import (
    Side,
    boundary_set,
    div_f2c,
    grad_c2f,
    grad_c2f_lift,
    interp_c2f,
    interp_f2n,
    interp_n2c,
    interp_n2f,
    laplacian,
)

G = StaggeredGrid(7, 5, 1.4, 0.8, origin=(0.3, -0.2))


def _lin(x, y):
    return 2.0 * x - 3.0 * y + 0.5


def _dirichlet(grid, f):
    """Pressure sides with the exact boundary-face values of f."""
    xe, ye, xc, yc = grid.x_edges, grid.y_edges, grid.x_centers, grid.y_centers
    return {"left": Side("pressure", f(xe[0], yc)), "right": Side("pressure", f(xe[-1], yc)),
            "bottom": Side("pressure", f(xc, ye[0])), "top": Side("pressure", f(xc, ye[-1]))}


def test_grad_exact_on_linear_with_pressure_sides():
    xc, yc = G.cell_centers()
    bcs = _dirichlet(G, _lin)
    Gx, Gy = grad_c2f(G, bcs)
    gx, gy = grad_c2f_lift(G, bcs)
    p = _lin(xc, yc).ravel()
    np.testing.assert_allclose(Gx @ p + gx, 2.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(Gy @ p + gy, -3.0, rtol=0, atol=1e-12)


def test_grad_closed_rows_zero_and_interior_exact():
    xc, yc = G.cell_centers()
    Gx, _Gy = grad_c2f(G)
    gx = (Gx @ _lin(xc, yc).ravel()).reshape(G.xface_shape)
    assert np.all(gx[[0, -1]] == 0.0)
    np.testing.assert_allclose(gx[1:-1], 2.0, atol=1e-12)


def test_div_exact_on_linear_faces():
    Dx, Dy = div_f2c(G)
    xf, _ = G.xface_centers()
    _, yf = G.yface_centers()
    d = Dx @ (xf**2).ravel() + Dy @ (3 * yf).ravel()
    xc, _ = G.cell_centers()
    np.testing.assert_allclose(d, (2 * xc + 3).ravel(), atol=1e-12)  # (x^2)' exact in the mean


def test_laplacian_exact_on_quadratic_interior_and_variable_linear():
    xc, yc = G.cell_centers()
    ones_x, ones_y = np.ones(G.xface_shape), np.ones(G.yface_shape)
    A, b = laplacian(G, ones_x, ones_y)
    L = (A @ (xc**2 + 2 * yc**2).ravel()).reshape(G.shape)
    np.testing.assert_allclose(L[1:-1, 1:-1], 2 + 4, atol=1e-10)
    # variable coefficient c = 1 + x + y (exact on faces), P linear: div(c grad P) = 2 - 3
    xf, yf = G.xface_centers()
    xg, yg = G.yface_centers()
    bcs = _dirichlet(G, _lin)
    A, b = laplacian(G, 1 + xf + yf, 1 + xg + yg, bcs)
    L = A @ _lin(xc, yc).ravel() + b
    np.testing.assert_allclose(L, -1.0, atol=1e-10)  # exact up to the boundary too


@pytest.mark.parametrize("bcs", [
    {}, {"left": "periodic", "right": "periodic"},
    {"bottom": "periodic", "top": "periodic", "left": ("pressure", 1.0)},
    {"left": ("flux", 0.3), "top": ("pressure", 0.0)},
])
def test_laplacian_symmetric_negative_semidefinite(bcs):
    rng = np.random.default_rng(1)
    cx = rng.uniform(0.1, 10, G.xface_shape)
    cy = rng.uniform(0.1, 10, G.yface_shape)
    A, _ = laplacian(G, cx, cy, bcs)
    assert abs(A - A.T).max() <= 1e-12 * abs(A).max()
    w = np.linalg.eigvalsh(A.toarray())
    assert w.max() <= 1e-10 * abs(w).max()
    has_dirichlet = any(boundary_set(bcs)[s].kind == "pressure" for s in boundary_set(bcs))
    if has_dirichlet:
        assert w.max() < -1e-6  # nonsingular
    else:
        assert abs(A @ np.ones(G.ncells)).max() < 1e-10  # null space: constants
        assert np.sum(np.abs(w) < 1e-8 * abs(w).max()) == 1


def test_flux_lifting_is_total_inflow():
    cx, cy = np.ones(G.xface_shape), np.ones(G.yface_shape)
    q = 0.7
    _, b = laplacian(G, cx, cy, {"left": ("flux", q), "top": ("flux", -0.2)})
    total = b.sum() * G.cell_area
    np.testing.assert_allclose(total, q * G.ly - 0.2 * G.lx, rtol=1e-13)


def _mms_error(n, bcs_kind):
    grid = StaggeredGrid(n, n, 1.0, 1.0)

    def p_exact(x, y):
        return np.sin(np.pi * x) * np.cos(np.pi * y) + x * y

    def c(x, y):
        return 1.0 + 0.5 * np.sin(2 * np.pi * x) * np.sin(2 * np.pi * y) + 0.3 * x

    def source(x, y, h=1e-5):
        def flux_x(x, y):
            return c(x, y) * (p_exact(x + h, y) - p_exact(x - h, y)) / (2 * h)

        def flux_y(x, y):
            return c(x, y) * (p_exact(x, y + h) - p_exact(x, y - h)) / (2 * h)
        return ((flux_x(x + h, y) - flux_x(x - h, y)) + (flux_y(x, y + h) - flux_y(x, y - h))) \
            / (2 * h)

    xf, yf = grid.xface_centers()
    xg, yg = grid.yface_centers()
    xc, yc = grid.cell_centers()
    if bcs_kind == "pressure":
        bcs = _dirichlet(grid, p_exact)
    else:  # flux on left/right (inflow = c dP/dn_out), pressure on bottom/top
        bcs = _dirichlet(grid, p_exact)
        ye = grid.y_centers
        dpdx = np.pi * np.cos(np.pi * 0.0) * np.cos(np.pi * ye) + ye
        bcs["left"] = Side("flux", -c(0.0, ye) * dpdx)
        dpdx1 = np.pi * np.cos(np.pi * 1.0) * np.cos(np.pi * ye) + ye
        bcs["right"] = Side("flux", c(1.0, ye) * dpdx1)
    A, b = laplacian(grid, c(xf, yf), c(xg, yg), bcs)
    p = spla.spsolve(A.tocsc(), source(xc, yc).ravel() - b)
    return np.sqrt(np.mean((p - p_exact(xc, yc).ravel()) ** 2))


@pytest.mark.parametrize("kind", ["pressure", "flux"])
def test_laplacian_second_order_manufactured(kind):
    e = [_mms_error(n, kind) for n in (16, 32, 64)]
    orders = np.log2(np.array(e[:-1]) / np.array(e[1:]))
    assert np.all(orders > 1.8), (e, orders)


def test_interpolations_exact_on_bilinear_and_rows_sum_to_one():
    xn, yn = G.nodes()
    f = (1 + 2 * xn) * (3 - yn)
    Nx, Ny = interp_n2f(G)
    xf, yf = G.xface_centers()
    xg, yg = G.yface_centers()
    np.testing.assert_allclose(Nx @ f.ravel(), ((1 + 2 * xf) * (3 - yf)).ravel(), atol=1e-12)
    np.testing.assert_allclose(Ny @ f.ravel(), ((1 + 2 * xg) * (3 - yg)).ravel(), atol=1e-12)
    xc, yc = G.cell_centers()
    np.testing.assert_allclose(interp_n2c(G) @ f.ravel(), ((1 + 2 * xc) * (3 - yc)).ravel(),
                               atol=1e-12)
    Fx, Fy = interp_f2n(G)
    np.testing.assert_allclose(Fx @ (2 * xf + 5).ravel(), (2 * xn + 5).ravel(), atol=1e-12)
    # y-faces -> nodes averages along x: exact in the interior, one-sided on the sides
    fy = (Fy @ (2 * xg + 5).ravel()).reshape(G.node_shape)
    np.testing.assert_allclose(fy[1:-1], (2 * xn + 5)[1:-1], atol=1e-12)
    Cx, Cy = interp_c2f(G)
    for M in (Nx, Ny, interp_n2c(G), Fx, Fy, Cx, Cy):
        np.testing.assert_allclose(np.asarray(M.sum(axis=1)).ravel(), 1.0, atol=1e-14)
    np.testing.assert_allclose((Cx @ _lin(xc, yc).ravel()).reshape(G.xface_shape)[1:-1],
                               _lin(xf, yf)[1:-1], atol=1e-12)


def test_periodic_gradient_wraps():
    grid = StaggeredGrid(8, 4, 1.0, 1.0)
    xc, _yc = grid.cell_centers()
    p = np.sin(2 * np.pi * xc)
    Gx, _ = grad_c2f(grid, {"left": "periodic", "right": "periodic"})
    g = (Gx @ p.ravel()).reshape(grid.xface_shape)
    np.testing.assert_allclose(g[0], g[-1], atol=1e-14)
    np.testing.assert_allclose(g[0], (p[0] - p[-1]) / grid.dx, atol=1e-14)


def test_bad_boundaries_raise():
    with pytest.raises(ValueError):
        boundary_set({"left": "periodic"})
    with pytest.raises(ValueError):
        boundary_set({"front": "closed"})
    with pytest.raises(ValueError):
        boundary_set({"left": "wall"})


@pytest.mark.parametrize("bcs", [{}, {"left": "periodic", "right": "periodic",
                                      "top": ("pressure", 2.0)},
                                 {"bottom": "periodic", "top": "periodic", "left": ("flux", 0.5)}])
def test_assembler_equals_laplacian(bcs):
    from fvdem.grid.operators import LaplacianAssembler
    rng = np.random.default_rng(5)
    cx, cy = rng.uniform(0.1, 3, G.xface_shape), rng.uniform(0.1, 3, G.yface_shape)
    A, b = laplacian(G, cx, cy, bcs)
    asm = LaplacianAssembler(G, bcs)
    A2, b2 = asm.assemble(cx, cy)
    assert abs(A - A2).max() < 1e-12 * abs(A).max()
    np.testing.assert_allclose(b2, b, atol=1e-12)
    np.testing.assert_allclose(A2.data[asm.diag_pos], A.diagonal(), rtol=1e-14)


def test_simple_pressure_correction_is_the_shared_laplacian():
    """SIMPLE's pressure-correction matrix (seed eq. 3.11) is -div(c grad P') of the shared
    operator with c = eps_f d_f A_f h_f on inner faces and eps_f d_f A_f h_f / 2 on a
    pressure side (the Laplacian's half-cell distance; d_f = 0 on the closed sides)."""
    from fvdem.grid.operators import Stencil5
    from fvdem.models.simple.kernels import pressure_matrix
    rng = np.random.default_rng(7)
    depth = 0.004
    eps = rng.uniform(0.3, 1.0, G.shape)
    dxc, dyc = rng.uniform(1e-4, 1e-3, G.xface_shape), rng.uniform(1e-4, 1e-3, G.yface_shape)
    dxc[0], dxc[-1], dyc[:, 0] = 0.0, 0.0, 0.0  # closed left, right, bottom; top: pressure
    st = Stencil5(G.shape)
    pressure_matrix(eps, dxc, dyc, G.dx, G.dy, depth, False, st.diag_pos, st.pW, st.pE,
                    st.pS, st.pN, st.matrix.data)
    ex = np.vstack([eps[:1], 0.5 * (eps[1:] + eps[:-1]), eps[-1:]])
    ey = np.hstack([eps[:, :1], 0.5 * (eps[:, 1:] + eps[:, :-1]), eps[:, -1:]])
    cx = ex * dxc * G.dy * depth * G.dx**2
    cy = ey * dyc * G.dx * depth * G.dy**2
    cy[:, -1] /= 2.0
    A, _ = laplacian(G, cx, cy, {"top": ("pressure", 0.0)})
    assert abs(st.matrix + A).max() < 1e-13 * abs(A).max()


def test_assembler_on_a_mesh_whose_flat_index_squared_overflows_int32():
    from fvdem.grid.operators import LaplacianAssembler
    g = StaggeredGrid(220, 220, 1.0, 1.0)  # ncells^2 > 2^31
    rng = np.random.default_rng(0)
    cx, cy = rng.uniform(0.1, 3, g.xface_shape), rng.uniform(0.1, 3, g.yface_shape)
    A2, _ = LaplacianAssembler(g, {"top": ("pressure", 0.0)}).assemble(cx, cy)
    A, _ = laplacian(g, cx, cy, {"top": ("pressure", 0.0)})
    assert abs(A - A2).max() < 1e-12 * abs(A).max()
    assert abs(A2 - A2.T).max() < 1e-12 * abs(A).max()


@pytest.mark.parametrize("wrap", [(False, False), (True, False), (False, True), (True, True)])
def test_array_averages_equal_the_sparse_operators(wrap):
    """mean_* (what the models call) are the same numbers as the sparse interp_* builders."""
    from fvdem.grid.operators import mean_c2f, mean_f2n, mean_n2c, mean_n2f
    bcs = {}
    if wrap[0]:
        bcs.update(left="periodic", right="periodic")
    if wrap[1]:
        bcs.update(bottom="periodic", top="periodic")
    rng = np.random.default_rng(7)
    c, nd = rng.standard_normal(G.shape), rng.standard_normal(G.node_shape)
    fx, fy = rng.standard_normal(G.xface_shape), rng.standard_normal(G.yface_shape)
    Cx, Cy = interp_c2f(G, bcs)
    np.testing.assert_allclose(mean_c2f(c, 0, wrap[0]).ravel(), Cx @ c.ravel(), rtol=1e-15)
    np.testing.assert_allclose(mean_c2f(c, 1, wrap[1]).ravel(), Cy @ c.ravel(), rtol=1e-15)
    Nx, Ny = interp_n2f(G)
    ax, ay = mean_n2f(nd)
    np.testing.assert_allclose(ax.ravel(), Nx @ nd.ravel(), rtol=1e-15)
    np.testing.assert_allclose(ay.ravel(), Ny @ nd.ravel(), rtol=1e-15)
    np.testing.assert_allclose(mean_n2c(nd).ravel(), interp_n2c(G) @ nd.ravel(), rtol=1e-14)
    Fx, Fy = interp_f2n(G, bcs)
    gx, gy = mean_f2n(fx, fy, wrap)
    np.testing.assert_allclose(gx.ravel(), Fx @ fx.ravel(), rtol=1e-15)
    np.testing.assert_allclose(gy.ravel(), Fy @ fy.ravel(), rtol=1e-15)


@pytest.mark.parametrize("bcs", [{}, {"left": "periodic", "right": "periodic",
                                      "top": ("pressure", 2.0), "bottom": ("flux", 0.7)},
                                 {"bottom": "periodic", "top": "periodic",
                                  "left": ("pressure", -1.0), "right": ("flux", -0.3)}])
def test_face_gradient_equals_sparse_gradient_and_lift(bcs):
    from fvdem.grid.operators import FaceGradient
    rng = np.random.default_rng(2)
    p = rng.standard_normal(G.shape)
    cx, cy = rng.uniform(0.5, 2, G.xface_shape), rng.uniform(0.5, 2, G.yface_shape)
    Gx, Gy = grad_c2f(G, bcs)
    lx, ly = grad_c2f_lift(G, bcs, cx, cy)
    gx, gy = FaceGradient(G, bcs)(p, cx, cy)
    np.testing.assert_allclose(gx.ravel(), Gx @ p.ravel() + lx, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(gy.ravel(), Gy @ p.ravel() + ly, rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("wrap", [(False, False), (True, True), (True, False)])
def test_stencil_writes_values_in_place_on_a_fixed_pattern(wrap):
    """Stencil5: the same CSR object every time, the values of the dense 5-point matrix."""
    from fvdem.grid.operators import Stencil5
    n1, n2 = 5, 4
    st = Stencil5((n1, n2), wrap)
    rng = np.random.default_rng(1)
    mats = []
    for _ in range(2):
        a = rng.uniform(0.1, 1.0, (5, n1, n2))
        A = st.set(*a)
        mats.append(A)
        dense = np.zeros((n1 * n2, n1 * n2))
        for i in range(n1):
            for j in range(n2):
                r = i * n2 + j
                dense[r, r] += a[0, i, j]
                for q, (di, dj) in enumerate(((-1, 0), (1, 0), (0, -1), (0, 1)), start=1):
                    ii, jj = i + di, j + dj
                    if wrap[0]:
                        ii %= n1
                    if wrap[1]:
                        jj %= n2
                    if 0 <= ii < n1 and 0 <= jj < n2:
                        dense[r, ii * n2 + jj] -= a[q, i, j]
        np.testing.assert_array_equal(A.toarray(), dense)
        np.testing.assert_array_equal(A.data[st.diag_pos], a[0].ravel())
    assert mats[0] is mats[1]


# -- the viscous stress of a staggered velocity component (fvdem.grid.operators.stress) -------
def _apply(coef, u):
    """The force ``-(aP u - sum a_nb u_nb - b)`` of :func:`diffusion_f2f` coefficients."""
    aP, aW, aE, aS, aN, b = coef
    f = -aP * u + b
    f[1:] += aW[1:] * u[:-1]
    f[:-1] += aE[:-1] * u[1:]
    f[:, 1:] += aS[:, 1:] * u[:, :-1]
    f[:, :-1] += aN[:, :-1] * u[:, 1:]
    return f


@pytest.mark.parametrize("axis", [0, 1])
def test_face_diffusion_exact_on_quadratics_and_conservative(axis):
    """div(c grad u) on the faces: exact (4 c V) for u = x^2 + y^2 with uniform c on the
    inner control volumes (central differences, second order); with random c and u and
    slipping walls the forces sum to zero over all faces (fluxes cancel pairwise, 1e-12);
    with no-slip walls to the wall stresses alone."""
    from fvdem.grid.operators import diffusion_f2f, mean_c2n

    g, D = G, 0.3
    c = np.full(g.shape, 1.7)
    if axis == 0:
        X, Y = np.meshgrid(g.x_edges, g.y_centers, indexing="ij")
        u = X**2 + Y**2
        f = _apply(diffusion_f2f(c, mean_c2n(c), (g.dx, g.dy), D, axis=0), u)
        inner = f[1:-1, 1:-1]
    else:
        X, Y = np.meshgrid(g.x_centers, g.y_edges, indexing="ij")
        u = X**2 + Y**2
        f = _apply(diffusion_f2f(c, mean_c2n(c), (g.dx, g.dy), D, axis=1), u.T).T
        inner = f[1:-1, 1:-1]
    np.testing.assert_allclose(inner, 4.0 * 1.7 * g.dx * g.dy * D, rtol=1e-10)
    rng = np.random.default_rng(2)
    c = rng.uniform(0.5, 2.0, g.shape)
    n1, n2 = (g.nx + 1, g.ny) if axis == 0 else (g.ny + 1, g.nx)
    u = rng.normal(size=(n1, n2))
    free = _apply(diffusion_f2f(c, mean_c2n(c), (g.dx, g.dy), D, axis=axis), u)
    assert abs(free.sum()) < 1e-12 * np.abs(free).sum()
    m = n1 - 1
    cw = (c[:, 0], c[:, -1]) if axis == 0 else (c[0], c[-1])
    walls = ((np.ones(m, bool), np.full(m, 0.3), cw[0]), (np.ones(m, bool), np.zeros(m), cw[1]))
    stuck = _apply(diffusion_f2f(c, mean_c2n(c), (g.dx, g.dy), D, *walls, axis=axis), u)
    h1, h2 = (g.dx, g.dy) if axis == 0 else (g.dy, g.dx)
    shear = 0.0
    for j, (_, val, cb) in ((0, walls[0]), (n2 - 1, walls[1])):
        for b in range(m):
            for i in (b, b + 1):
                shear -= cb[b] * (u[i, j] - val[b]) / (h2 / 2) * (h1 / 2) * D
    assert stuck.sum() == pytest.approx(shear, rel=1e-12)


def test_stress_transpose_vanishes_for_divergence_free_flow():
    """div(c (grad u)^T - 2/3 c div u I) = c grad(div u) = 0 for a discretely
    divergence-free field (from a stream function zero on the walls) with uniform c, on
    every control volume of both components (to 1e-12 of the terms); and it is not zero
    for a compressing field (the test can fail)."""
    from fvdem.grid.operators import mean_c2n, stress_transpose_f2f

    g, D = G, 0.3
    rng = np.random.default_rng(5)
    psi = np.zeros((g.nx + 1, g.ny + 1))
    psi[1:-1, 1:-1] = rng.normal(size=(g.nx - 1, g.ny - 1))
    u = np.diff(psi, axis=1) / g.dy
    v = -np.diff(psi, axis=0) / g.dx
    c = np.full(g.shape, 0.8)
    scale = 0.8 * (np.abs(u).max() / g.dx + np.abs(v).max() / g.dy) * g.dx * D
    for axis in (0, 1):
        f = stress_transpose_f2f(u, v, c, mean_c2n(c), (g.dx, g.dy), D, axis)
        assert np.abs(f[1:-1]).max() < 1e-12 * scale
    u2 = u + rng.normal(size=u.shape)
    f = stress_transpose_f2f(u2, v, c, mean_c2n(c), (g.dx, g.dy), D, 0)
    assert np.abs(f[1:-1]).max() > 1e-3 * scale
