"""The dispersion study at the seed's scales and at the matched scale
(``fvdem_studies.dispersion.scales``; docs/studies/dispersion.md, "Scales")."""

from pathlib import Path

import numpy as np
import pytest

import fvdem
from fvdem_studies.dispersion import inflow
from fvdem_studies.dispersion import scales as S

CASE = Path(__file__).resolve().parents[2] / "cases" / "dispersion"


def test_a_scale_is_the_case_at_another_froude_number():
    """l0 = (81 K^2 mu^2 Fr / (rho_p^2 g))^(1/3) (seed eq. 2.17): the grain radius is l0 at
    every scale, and d = 100 um is Fr = (100 um / 41.87 um)^3 = 13.6."""
    base = S.scales(CASE)
    assert base["d"] == pytest.approx(2 * 2.0934e-5, rel=1e-4)
    for d in (S.MATCHED_D, S.SIMPLE_D):
        sc = S.scales(CASE, d)
        assert sc["d"] == pytest.approx(d, rel=1e-12)
        assert sc["l0"] == pytest.approx(d / 2, rel=1e-12)
        assert sc["fr"] == pytest.approx((d / base["d"]) ** 3, rel=1e-12)
        assert sc["U0"] / base["U0"] == pytest.approx((d / base["d"]) ** 2, rel=1e-12)


def test_the_darcy_flow_through_the_medium_is_the_same_in_u0_at_every_scale():
    """Steady Darcy flow is scale-free in the seed's units, so the matched scale keeps the
    case's flow mapping (4.1572 U0) without a new Darcy solve."""
    q1 = inflow(CASE)
    # inflow() is in the case's own U0; the run at the matched scale reads its U0
    q2 = inflow(CASE, S.scale_overrides(CASE, S.MATCHED_D)) * S.scales(CASE)["U0"] / \
        S.scales(CASE, S.MATCHED_D)["U0"]
    assert q1 == pytest.approx(4.1572, rel=2e-5)
    assert q2 == pytest.approx(q1, rel=1e-9)
    case = fvdem.load_case(CASE, {**S.scale_overrides(CASE, S.MATCHED_D),
                                  "fluid.model": "simple",
                                  "fluid.boundaries.bottom": {"velocity": [0.0, 4.1572]}})
    v = case.fluid.boundaries["bottom"].value
    assert np.ravel(v)[-1] == pytest.approx(4.1572 * S.scales(CASE, S.MATCHED_D)["U0"],
                                            rel=1e-12)


def test_similar_inflow_gives_a_lone_4mm_grain_the_lift_of_a_42um_grain():
    """The seed's SIMPLE drive is not given: the 4 mm run gets the inflow at which the
    closure (eps = 1: Schiller-Naumann) gives a lone grain the drag / weight that the
    case's inflow gives a 42 um grain (0.434; Stokes x (1 + 0.15 Re^0.687) at Re = 0.17)."""
    base, big = S.scales(CASE), S.scales(CASE, S.SIMPLE_D)
    u_small = 4.1572 * base["U0"]
    re = 1.205 * u_small * base["d"] / 1.8e-5
    stokes = 18 * 1.8e-5 * u_small / (2700 * 9.81 * base["d"] ** 2)
    lift = S.lone_grain_lift(u_small, base["d"], 2700.0)
    assert lift == pytest.approx(stokes * (1 + 0.15 * re**0.687), rel=1e-9)
    assert lift == pytest.approx(0.434, abs=1e-3)
    u = S.similar_inflow(CASE, 4.1572, S.SIMPLE_D) * big["U0"]
    assert S.lone_grain_lift(u, S.SIMPLE_D, 2700.0) == pytest.approx(lift, rel=1e-9)
    assert u == pytest.approx(10.88, abs=0.01)        # C_D = 0.43 there (Re ~ 2900)


def test_the_runs_are_the_case_with_scale_and_coupling_overrides():
    runs = S.sweep_runs(CASE, (2010,))
    assert set(runs) == {f"scales-{n}-2010" for n in S.RUNS}
    seed = runs["scales-darcy-seed-2010"]
    assert set(seed) == {"fluid.model", "particles.region"}
    m = runs["scales-simple-matched-2010"]
    tau = S.scales(CASE, S.MATCHED_D)["tau"]
    assert m["fluid.darcy.fr"] == pytest.approx(13.625, rel=1e-4)
    assert m["fluid.simple.ramp_time"] == pytest.approx(2 * tau, rel=1e-12)
    assert m["fluid.simple.coupling.void_fraction"] == "smoothed"
    assert m["fluid.simple.coupling.slip"] == "undisturbed"
    assert "fluid.simple.coupling.void_fraction" not in runs["scales-simple-matched-cell-2010"]
    big = runs["scales-simple-seed-2010"]
    assert big["contact.stiffness"] * (np.pi / 6 * 0.004**3 * 2700 * 9.81 / 0.002) == \
        pytest.approx(6400.0, rel=1e-9)


def _lone_grain(tmp_path, overrides):
    """F_y / W of one grain held at the middle of the case's box (no medium) in the case's
    inflow (4.1572 U0), after 40 gas steps of 0.2 tau (steady)."""
    import tomllib

    import tomli_w
    raw = tomllib.loads((CASE / "case.toml").read_text())
    raw["particles"].pop("file")
    raw["particles"]["region"] = [{"fill": "square", "box": [70.9, 59.0, 73.1, 61.0]}]
    raw.pop("compare")
    d = tmp_path / "lone"
    d.mkdir(exist_ok=True)
    (d / "case.toml").write_text(tomli_w.dumps(raw))
    case = fvdem.load_case(d, {"fluid.boundaries.bottom": {"velocity": [0.0, 4.1572]},
                               **overrides})
    sim = fvdem.Simulation(case, write=False)
    p = sim.particles
    assert p.n == 1
    tau = S.scales(d, S.MATCHED_D)["tau"] if "fluid.darcy.fr" in overrides else \
        S.scales(d)["tau"]
    for k in range(40):
        sim.fluid.advance(p, 0.2 * tau, k * 0.2 * tau)
    return float(sim.fluid.grain_forces(p)[0, 1] / (p.mass[0] * 9.81))


def test_at_the_matched_scale_the_smoothed_coupling_gives_a_lone_grain_its_drag(tmp_path):
    """Why the matched scale and its coupling (docs/studies/dispersion.md, "Scales"): a lone
    100 um grain in the case's inflow (Re = 2.3) gets, with smoothed / undisturbed, the
    closure's drag at the inflow within 6 % (docs/coupling.md: +3 % at Re = 1-10, Wen-Yu's
    eps^-2.7 at the kernel's solid fraction included); with the seed's cell coupling a
    fraction of it (its own cell's slowed gas). Darcy's force is the cut-off's, the same
    F/W at every scale (1.15 at 4 U0, here 4.16 U0). Measured: closure 0.525 W, smoothed
    0.545, cell 0.284, Darcy 1.197 at both scales."""
    ov = S.scale_overrides(CASE, S.MATCHED_D)
    u = 4.1572 * S.scales(CASE, S.MATCHED_D)["U0"]
    closure = S.lone_grain_lift(u, S.MATCHED_D, 2700.0)
    f = {name: _lone_grain(tmp_path, {**ov, "fluid.model": "simple", **extra})
         for name, extra in (("cell", {}), ("smoothed", S.SMOOTHED))}
    darcy = _lone_grain(tmp_path, {**ov, "fluid.model": "darcy"})
    seed_darcy = _lone_grain(tmp_path, {"fluid.model": "darcy"})
    print(f"lone 100 um grain, F/W: closure {closure:.4f}, SIMPLE cell {f['cell']:.4f}, "
          f"smoothed {f['smoothed']:.4f}; Darcy {darcy:.4f} (42 um: {seed_darcy:.4f})")
    assert f["smoothed"] == pytest.approx(closure, rel=0.06)
    assert f["cell"] < 0.6 * closure
    assert darcy == pytest.approx(seed_darcy, rel=1e-6)
    assert darcy > 2 * closure


def test_the_pressure_driven_simple_run_holds_darcys_pressure_difference_in_pa():
    """The same drive (docs/studies/dispersion.md, "Scales: the same drive"): the SIMPLE run
    ``simple-matched-dp`` gets the case's Darcy pressures (0.008 P0 at the bottom, 0 at the
    top) in place of the inflow; at 100 um P0 = rho_p l0 g / Pe (seed eq. 2.18) =
    2700 * 50e-6 * 9.81 / 2e-4 = 6621.75 Pa, so dP = 52.974 Pa, the same in Pa as the
    Darcy run at that scale holds."""
    dr = S.darcy_drive(CASE, S.MATCHED_D)
    p0 = 2700.0 * 0.5 * S.MATCHED_D * 9.81 / 2e-4
    assert dr["P0_Pa"] == pytest.approx(p0, rel=1e-12)
    assert dr["dp_P0"] == pytest.approx(0.008, rel=1e-12)
    assert dr["dp_Pa"] == pytest.approx(52.974, rel=1e-12)
    # the case's own scale: the case's header, 0.008 P0 = 22.2 Pa (P0 = 2772.4 Pa)
    assert S.darcy_drive(CASE)["dp_Pa"] == pytest.approx(0.008 * 2772.4, rel=1e-4)
    runs = S.sweep_runs(CASE, (2010,), ("darcy-matched", "simple-matched-dp"))
    ov = runs["scales-simple-matched-dp-2010"]
    assert ov["fluid.model"] == "simple"
    assert ov["fluid.simple.coupling.void_fraction"] == "smoothed"
    assert "drive" not in ov
    sides = {}
    for run in runs:
        b = fvdem.load_case(CASE, runs[run]).fluid.boundaries
        sides[run] = [(p.kind, p.value) for s in ("bottom", "top") for p in b[s].patches]
    simple, darcy = sides["scales-simple-matched-dp-2010"], sides["scales-darcy-matched-2010"]
    assert [k for k, _ in simple] == ["pressure", "pressure"]
    assert [v for _, v in simple] == pytest.approx([v for _, v in darcy], rel=1e-12)
    assert simple[0][1] - simple[1][1] == pytest.approx(dr["dp_Pa"], rel=1e-12)
    assert S.imposed_dp(CASE, "simple-matched-dp") == pytest.approx(dr["dp_Pa"], rel=1e-12)
    assert np.isnan(S.imposed_dp(CASE, "simple-matched"))      # an inflow


def test_a_variant_replaces_its_own_rows_of_the_committed_table_and_keeps_the_others():
    old = [{"run": r, "total": str(t), "x": "old"} for r in ("darcy-matched", "simple-matched")
           for t in (1600, 2010)]
    new = [{"run": "simple-matched-dp", "total": 2010, "x": "new"},
           {"run": "simple-matched-dp", "total": 1600, "x": "new"},
           {"run": "simple-matched", "total": 2010, "x": "new"}]
    out = S.merged(old, new, tuple(S.RUNS))
    assert [(r["run"], int(r["total"]), r["x"]) for r in out] == [
        ("darcy-matched", 1600, "old"), ("darcy-matched", 2010, "old"),
        ("simple-matched", 1600, "old"), ("simple-matched", 2010, "new"),
        ("simple-matched-dp", 1600, "new"), ("simple-matched-dp", 2010, "new")]


def test_under_darcys_pressure_difference_the_fixed_medium_passes_more_gas_under_simple():
    """docs/studies/dispersion.md, "the same drive": the fixed medium alone at 100 um under
    dP = 52.97 Pa passes, by definition, the case's mapped flow 4.1572 U0 under Darcy, and
    5.59 U0 under SIMPLE smoothed / undisturbed, steady after 30 gas steps of 0.2 tau (the
    same flow after 60 to 1e-4): SIMPLE's medium is the more permeable, so the collapse of
    its flow with mobile grains in the way is theirs, not the medium's."""
    from fvdem_studies.dispersion.same_drive import fixed_medium_flow
    ov = {**S.scale_overrides(CASE, S.MATCHED_D), **S.pressure_sides(CASE)}
    darcy = fixed_medium_flow(CASE, {**ov, "fluid.model": "darcy"})
    assert darcy == pytest.approx(4.1572, rel=2e-5)
    simple = {n: fixed_medium_flow(CASE, {**ov, "fluid.model": "simple", **S.SMOOTHED},
                                   steps=n) for n in (30, 60)}
    assert simple[30] == pytest.approx(simple[60], rel=1e-4)
    assert simple[60] == pytest.approx(5.59, rel=0.01)
    assert simple[60] > 1.3 * darcy


def test_darcy_driven_as_simple_is_gets_the_mapped_inflow_and_holds_no_pressure_difference():
    """``darcy-matched-q``: Darcy at 100 um with SIMPLE's drive, the mapped inflow
    4.1572 U0 (0.3399 m/s at U0 = 0.0817 m/s) at the bottom, the top at 0."""
    ov = S.sweep_runs(CASE, (2010,), ("darcy-matched-q",))["scales-darcy-matched-q-2010"]
    case = fvdem.load_case(CASE, ov)
    assert case.fluid.model == "darcy"
    bottom = case.fluid.boundaries["bottom"].patches[0]
    assert bottom.kind == "velocity"
    assert bottom.value[1] == pytest.approx(4.1572 * S.scales(CASE, S.MATCHED_D)["U0"],
                                            rel=1e-12)
    assert bottom.value[1] == pytest.approx(0.3399, rel=1e-3)
    assert np.isnan(S.imposed_dp(CASE, "darcy-matched-q"))
