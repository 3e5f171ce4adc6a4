"""``fvdem check`` of a gas case: minimum fluidisation and terminal velocities (issue 20
item 8, src/fvdem/coupling/fluidisation.py), against values computed by hand.

Glass-like grains of 2700 kg/m^3 in air (1.205 kg/m^3, 1.8e-5 Pa s), g = 9.81 m/s^2.
For d = 4 mm: Ar = d^3 rho_g (rho_s - rho_g) g / mu^2
= 6.4e-8 * 1.205 * 2698.795 * 9.81 / 3.24e-10 = 6.30175e6;
Wen & Yu (1966): Re_mf = sqrt(33.7^2 + 0.0408 Ar) - 33.7 = sqrt(258249.3) - 33.7 = 474.48,
U_mf = Re mu / (rho_g d) = 1.7719 m/s; the terminal Reynolds number is above 1000, where
Schiller-Naumann's C_D = 0.44: Re_t = sqrt(4/3 Ar / 0.44) = 4369.9, U_t = 16.319 m/s.
"""

from __future__ import annotations

import math
import re

import pytest

from fvdem.tools.check import fluidisation_lines
from fvdem.tools.cli import main
from fvdem.coupling import fluidisation as fz

AIR = dict(rho_s=2700.0, rho_g=1.205, mu=1.8e-5, g=9.81)


def test_hand_computed_4mm_grain():
    assert fz.archimedes(0.004, **AIR) == pytest.approx(6.30175e6, rel=1e-5)
    u, re_mf = fz.umf_wen_yu(0.004, **AIR)
    assert re_mf == pytest.approx(474.48, rel=1e-4) and u == pytest.approx(1.7719, rel=1e-4)
    ut, re_t = fz.terminal_velocity(0.004, **AIR)
    assert re_t == pytest.approx(4369.9, rel=1e-4) and ut == pytest.approx(16.319, rel=1e-4)


def test_terminal_velocity_in_the_intermediate_and_stokes_regimes():
    # Schiller-Naumann below Re 1000: Re_t (1 + 0.15 Re_t^0.687) = Ar / 18 exactly
    for d in (2e-5, 1e-4, 5e-4, 1e-3):
        ar = fz.archimedes(d, **AIR)
        ut, re_t = fz.terminal_velocity(d, **AIR)
        assert re_t < 1000
        assert re_t * (1.0 + 0.15 * re_t**0.687) == pytest.approx(ar / 18.0, rel=1e-9)
    # Stokes: U_t -> (rho_s - rho_g) g d^2 / (18 mu) as Re -> 0 (2 % at d = 20 um, Re 0.04)
    d = 2e-5
    stokes = (2700.0 - 1.205) * 9.81 * d * d / (18.0 * 1.8e-5)
    ut, re_t = fz.terminal_velocity(d, **AIR)
    assert ut == pytest.approx(stokes / (1.0 + 0.15 * re_t**0.687), rel=1e-9)
    assert abs(ut / stokes - 1.0) < 0.02


def test_ergun_limits():
    eps = 0.45
    # viscous limit (small grains): U_mf = eps^3 d^2 (rho_s - rho_g) g / (150 mu (1 - eps))
    d = 2e-5
    u, _ = fz.umf_ergun(d, eps, **AIR)
    visc = eps**3 * d * d * (2700.0 - 1.205) * 9.81 / (150.0 * 1.8e-5 * (1.0 - eps))
    assert u == pytest.approx(visc, rel=1e-3)
    # inertial limit (large grains): U_mf^2 = eps^3 d (rho_s - rho_g) g / (1.75 rho_g)
    d = 0.05
    u, _ = fz.umf_ergun(d, eps, **AIR)
    inert = math.sqrt(eps**3 * d * (2700.0 - 1.205) * 9.81 / (1.75 * 1.205))
    assert u == pytest.approx(inert, rel=0.02)
    # Wen & Yu's constants are Ergun's at eps_mf with 1/eps^3 = 14, (1 - eps)/eps^3 = 11:
    # eps = 0.415 gives 1/eps^3 = 14.0 and (1 - eps)/eps^3 = 8.19, so Ergun there is faster
    assert fz.umf_ergun(0.004, 0.415, **AIR)[0] > fz.umf_wen_yu(0.004, **AIR)[0]


def _numbers(line, name):
    return [float(x) for x in re.findall(rf"{name} = ([0-9.eE+-]+)", line)]


BED = {"domain.gravity": [0.0, -9.81], "time.dt": "auto", "time.end": 0.01,
       "particles.region": [{"fill": "square", "box": [0.0, 0.044, 0.088, 0.132],
                             "pitch": 0.0044}],
       "fluid.boundaries": {"bottom": {"velocity": [0.0, 3.0]}, "top": {"pressure": 0.0}}}


def test_check_lines_of_a_simple_bed(make_case):
    case = make_case("bed", BED)
    lines = fluidisation_lines(case)
    text = "\n".join(lines)
    # 20 x 20 grains of 4 mm at pitch 4.4 mm: bounding box (19 p + d)^2, area fraction
    n, w = 400, 19 * 0.0044 + 0.004
    phi2 = n * math.pi * 0.002**2 / w**2
    eps = 1.0 - phi2 * 2.0 / 3.0  # slab mapping, depth = d: 1 - eps3 = (1 - eps2) 2d / (3D)
    assert f"area fraction {phi2:.3f}" in text and f"void fraction {eps:.3f}" in text
    ergun = fz.umf_ergun(0.004, eps, **AIR)[0]
    umf_line = next(s for s in lines if "Wen & Yu" in s)
    wy, er = _numbers(umf_line, "U_mf")
    assert wy == pytest.approx(1.7719, rel=1e-4) and er == pytest.approx(ergun, rel=1e-3)
    ut = _numbers(next(s for s in lines if "terminal" in s), "U_t")[0]
    assert ut == pytest.approx(16.319, rel=1e-4)
    # the lattice (0.655) is looser than a settled bed: Ergun at area fraction 0.8 too
    settled = next(s for s in lines if "settled" in s)
    eps_s = 1.0 - 0.8 * 2.0 / 3.0
    assert f"(void fraction {eps_s:.3f})" in settled
    assert _numbers(settled, "U_mf")[0] == pytest.approx(fz.umf_ergun(0.004, eps_s, **AIR)[0],
                                                         rel=1e-3)
    inflow = next(s for s in lines if "inflow bottom" in s)
    assert f"= {3.0 / 1.7719:.3g} U_mf (Wen-Yu)" in inflow
    assert f"{3.0 / ergun:.3g} U_mf (Ergun)" in inflow and f"{3.0 / 16.319:.3g} U_t" in inflow


def test_flux_inflow_and_pressure_driven_bed(make_case):
    case = make_case("bed", {**BED, "fluid.boundaries": {"bottom": {"flux": 0.088 * 0.5},
                                                         "top": {"pressure": 0.0}}})
    inflow = next(s for s in fluidisation_lines(case) if "inflow bottom" in s)
    assert "superficial U = 0.5 m/s" in inflow  # flux / width
    case = make_case("bed", {**BED, "fluid.boundaries": {"bottom": {"pressure": 300.0},
                                                         "top": {"pressure": 0.0}}},
                     name="p")
    line = next(s for s in fluidisation_lines(case) if "pressure bottom - top" in s)
    # buoyant weight per area: 400 grains of (4/3) pi r^3 rho_s (1 - rho_g/rho_s) g / (L D)
    w = 400 * 4.0 / 3.0 * math.pi * 0.002**3 * (2700.0 - 1.205) * 9.81 / (0.088 * 0.004)
    assert f"({w:.4g} Pa over 0.088 m" in line and f"= {300.0 / w:.3g} x" in line


def test_no_gravity_says_so(make_case):
    assert "no fluidisation velocities" in fluidisation_lines(make_case("bed"))[0]


def test_fvdem_check_prints_them(case_dir, capsys):
    d = case_dir("bed", BED)
    assert main(["check", str(d)]) == 0
    out = capsys.readouterr().out
    assert "U_mf = 1.772 m/s (Re_mf = 474.5; Wen & Yu 1966)" in out
    assert "U_t = 16.32 m/s" in out


def test_a_varying_inflow_is_shown_over_the_run(make_case):
    """A sinusoidal inflow (mean 2, amplitude 1 m/s) is given at t = 0 and as its range
    over the run, [mean - amplitude, mean + amplitude] to 1e-4 (the new user's finding:
    the t = 0 value alone said nothing of a pulsed bed)."""
    case = make_case("bed", {**BED, "time.end": 0.5, "fluid.boundaries": {
        "bottom": {"velocity": {"mean": [0.0, 2.0], "amplitude": [0.0, 1.0],
                                "frequency": 10.0}},
        "top": {"pressure": 0.0}}})
    lines = fluidisation_lines(case)
    band = next(s for s in lines if "inflow bottom over the run" in s)
    lo, hi = (float(x) for x in re.search(r"from ([0-9.e+-]+) to ([0-9.e+-]+) m/s",
                                          band).groups())
    assert lo == pytest.approx(1.0, abs=1e-4) and hi == pytest.approx(3.0, abs=1e-4)
    assert f"{1.0 / 1.7719:.3g}-{3.0 / 1.7719:.3g} U_mf (Wen-Yu)" in band
    assert "it varies" in next(s for s in lines if s.startswith("gas       inflow bottom "))


@pytest.mark.parametrize("edge, warned", [(0.0352, False), (0.037, True)])
def test_a_patch_off_the_face_edges_is_warned_with_the_faces_it_covers(make_case, edge,
                                                                      warned):
    """Patches own the faces whose centres they hold (8.8 mm faces here): a 15 m/s jet
    patch [0.037, 0.051] m covers the faces [0.0352, 0.0528] m, so its flow is 15 x
    0.0176, not 15 x 0.014 m^2/s; a patch on face edges has no warning."""
    from fvdem.tools.check import patch_span_lines
    hi = 0.0528 if not warned else 0.051
    case = make_case("bed", {**BED, "fluid.boundaries": {
        "bottom": [{"span": [0.0, edge], "velocity": [0.0, 1.0]},
                   {"span": [edge, hi], "velocity": [0.0, 15.0]},
                   {"span": [hi, 0.088], "velocity": [0.0, 1.0]}],
        "top": {"pressure": 0.0}}}, name=f"p{warned}")
    lines = patch_span_lines(case)
    if not warned:
        assert lines == []
        return
    jet = next(s for s in lines if "bottom[1]" in s)
    assert "cover [0.0352, 0.0528] m" in jet
    assert f"15 m/s x 0.0176 m = {15 * 0.0176:.4g} m^2/s" in jet and "not x 0.014 m" in jet
