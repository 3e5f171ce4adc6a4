"""Initial grains of a case: CSV files, random and lattice fills, walls of grains.

Fills are applied in order (walls of grains, the CSV file, then each region); a
later fill never overlaps an earlier one: random fills avoid earlier grains,
lattice fills leave out the sites that would overlap them.

All fills are reproducible: one ``numpy.random.Generator`` seeded by ``[case] seed``.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from fvdem.particles import sizes
from fvdem.particles.candidates import random_fill  # noqa: F401  (used here and by tests)

CSV_COLUMNS = ("x", "y", "vx", "vy", "radius", "fixed", "omega")


def _diameters(spec, n, rng):
    return sizes.sample(spec, n, rng)


def _dmax(spec):
    return sizes.dmax(spec)


_CSV_HELP = ("columns: x, y, vx, vy, radius, fixed, omega; x, y, radius in m, vx, vy in m/s, "
             "fixed 0/1, omega in rad/s; x, y, radius required")


def read_csv(path: Path, file: str, problems: list, key: str = "particles.file"):
    """Grains from a CSV with header x, y, vx, vy, radius, fixed (SI units).

    UTF-8 (a byte-order mark is allowed); spaces around names and values are
    ignored (``x, y, vx, vy, radius, fixed`` as the docs show it); blank lines are
    skipped. Every problem becomes one line in ``problems`` naming the file, the
    line and the allowed columns; the function then returns None.
    """
    from fvdem.io.inputs import decode_text, read_input_bytes
    from fvdem.errors import CaseError
    try:
        text = decode_text(read_input_bytes(path, "particles file"), path, "particles file")
    except OSError as exc:
        problems.append(f"{file}: '{key}' = {str(path)!r} cannot be read: "
                        f"{exc.strerror or exc}")
        return None
    except CaseError as exc:
        problems.extend(exc.problems)
        return None
    lines = [(k, row) for k, row in enumerate(csv.reader(text.splitlines(),
                                                         skipinitialspace=True), start=1)
             if any(v.strip() for v in row)]
    header = [h.strip() for h in lines[0][1]] if lines else []
    missing = [c for c in ("x", "y", "radius") if c not in header]
    if missing:
        problems.append(f"{path}: line 1: missing column(s) {', '.join(missing)} in header "
                        f"{', '.join(header)!r} ({_CSV_HELP})")
        return None
    unknown = [h for h in header if h not in CSV_COLUMNS]
    if unknown or len(set(header)) != len(header):
        import difflib
        hints = [repr(u) + (f" (did you mean {near[0]!r}?)" if (
            near := difflib.get_close_matches(u, CSV_COLUMNS, n=1)) else "") for u in unknown]
        what = f"unknown column(s) {', '.join(hints)}" if unknown else "a column given twice"
        problems.append(f"{path}: line {lines[0][0]}: {what} ({_CSV_HELP})")
        return None
    where = {c: header.index(c) for c in header}
    a = np.zeros((len(lines) - 1, len(CSV_COLUMNS)))
    for n, (k, row) in enumerate(lines[1:]):
        if len(row) != len(header):
            problems.append(f"{path}: line {k}: {len(row)} values, the header has "
                            f"{len(header)} columns ({', '.join(header)})")
            return None
        try:
            for j, c in enumerate(CSV_COLUMNS):
                v = row[where[c]].strip() if c in where else ""
                a[n, j] = float(v) if v else (math.nan if c in ("x", "y", "radius") else 0.0)
        except ValueError:
            problems.append(f"{path}: line {k}: not a number in {', '.join(row)!r} ({_CSV_HELP})")
            return None
    col = {c: a[:, j] for j, c in enumerate(CSV_COLUMNS)}
    checks = ((~np.isfinite(a).all(axis=1), "a missing or non-finite value (x, y, radius in m, "
               "vx, vy in m/s, omega in rad/s must be finite numbers)"),
              (~(col["radius"] > 0), "radius must be > 0 m"),
              (~np.isin(col["fixed"], (0.0, 1.0)), "fixed must be 0 or 1"))
    for bad, why in checks:
        if bad.any():
            n = int(np.flatnonzero(bad)[0])
            problems.append(f"{path}: line {lines[n + 1][0]} (grain {n}): {why}; got "
                            f"{', '.join(lines[n + 1][1])}")
            return None
    return dict(position=np.column_stack([col["x"], col["y"]]),
                velocity=np.column_stack([col["vx"], col["vy"]]), radius=col["radius"].copy(),
                fixed=col["fixed"] != 0, angular_velocity=col["omega"].copy())


def lattice(box, pitch, kind, rmax):
    """Centres of a square or hexagonal lattice inside ``box``, grains fully inside."""
    x0, y0, x1, y1 = box
    if kind == "square":
        xs = np.arange(x0 + rmax, x1 - rmax + 1e-12 * pitch, pitch)
        ys = np.arange(y0 + rmax, y1 - rmax + 1e-12 * pitch, pitch)
        X, Y = np.meshgrid(xs, ys, indexing="ij")
        return np.column_stack([X.ravel(), Y.ravel()])
    dy = pitch * math.sqrt(3.0) / 2.0
    pts = []
    ys = np.arange(y0 + rmax, y1 - rmax + 1e-12 * pitch, dy)
    for row, y in enumerate(ys):
        off = 0.5 * pitch if row % 2 else 0.0
        xs = np.arange(x0 + rmax + off, x1 - rmax + 1e-12 * pitch, pitch)
        pts.append(np.column_stack([xs, np.full(xs.size, y)]))
    return np.concatenate(pts) if pts else np.zeros((0, 2))


def wall_grains(domain, side, diameter):
    """A row of touching fixed grains centred on one side of the domain.

    Along a periodic direction the row tiles the period (no grain twice at the seam).
    """
    x0, y0 = domain.origin
    lx, ly = domain.size
    r = diameter / 2.0
    b = domain.boundaries
    if side in ("left", "right"):
        per = b.bottom == "periodic"
        n = max(int(round(ly / diameter)) + (0 if per else 1), 2)
        ys = np.linspace(y0, y0 + ly, n, endpoint=not per)
        xs = np.full(n, x0 if side == "left" else x0 + lx)
    else:
        per = b.left == "periodic"
        n = max(int(round(lx / diameter)) + (0 if per else 1), 2)
        xs = np.linspace(x0, x0 + lx, n, endpoint=not per)
        ys = np.full(n, y0 if side == "bottom" else y0 + ly)
    return np.column_stack([xs, ys]), np.full(n, r)


def build_initial(pcfg, regions, domain, cdir, seed, file, problems, csv_scale=(1.0, 1.0),
                  report=None, contact=None, time=None):
    """All initial grains: wall grains, CSV grains, then region fills in order.

    ``csv_scale`` = (length, velocity) factors applied to the CSV columns (a case in
    the seed's Darcy units gives them in l0 and U0). ``report``, a list, receives one
    line per region: its stated and realised size distribution
    (:func:`fvdem.particles.sizes.realised_line`). ``contact`` and ``time`` (the case's
    sections) give a ``fill = "pour"`` region its contact law and step
    (:func:`fvdem.particles.pour.pour`).

    Returns dict(position (N,2) m, velocity (N,2) m/s, radius (N,) m, fixed (N,) bool,
    angular_velocity (N,) rad/s: the CSV's omega column, zero elsewhere).
    """
    rng = np.random.default_rng(seed)
    P, V, R, F, W = [], [], [], [], []
    if getattr(pcfg, "state", None):  # fvdem new --from --at: the grains of another case
        got = read_csv(cdir / pcfg.state["file"], file, problems, "particles.state.file")
        if got is None:
            return None
        init = dict(position=got["position"] * csv_scale[0],
                    velocity=got["velocity"] * csv_scale[1], radius=got["radius"] * csv_scale[0],
                    fixed=got["fixed"],
                    angular_velocity=got["angular_velocity"] * csv_scale[1] / csv_scale[0])
        if report is not None:
            report.append(f"particles.state: {len(init['radius'])} grains of "
                          f"{pcfg.state.get('case', '?')} at t = {pcfg.state.get('time', '?')} s "
                          "(the case's walls of grains, file and regions are not used)")
        _check_initial(init, domain, pcfg, file, problems)
        return init
    dmax = _dmax(pcfg.diameter)
    # walls of fixed grains first, with unique corner grains
    wall_pos = []
    for side in ("left", "right", "bottom", "top"):
        if getattr(domain.boundaries, side) == "grains":
            pos, rad = wall_grains(domain, side, dmax)
            wall_pos.append(pos)
    if wall_pos:
        wp = np.unique(np.round(np.concatenate(wall_pos), 12), axis=0)
        P.append(wp)
        V.append(np.zeros_like(wp))
        R.append(np.full(len(wp), dmax / 2))
        F.append(np.ones(len(wp), bool))
        W.append(np.zeros(len(wp)))
    if pcfg.file is not None:
        got = read_csv((cdir / pcfg.file), file, problems)
        if got is None:
            return None
        P.append(got["position"] * csv_scale[0])
        V.append(got["velocity"] * csv_scale[1])
        R.append(got["radius"] * csv_scale[0])
        F.append(got["fixed"])
        W.append(got["angular_velocity"] * csv_scale[1] / csv_scale[0])
    for k, reg in enumerate(regions):
        dspec = reg.diameter if reg.diameter is not None else pcfg.diameter
        rmax = _dmax(dspec) / 2.0
        if reg.fill in ("square", "hex"):
            pitch = reg.pitch if reg.pitch is not None else 2.0 * rmax * 1.0001
            pos = lattice(reg.box, pitch, reg.fill, rmax)
            rad = _diameters(dspec, len(pos), rng) / 2.0
            if P:  # leave out lattice sites that would overlap grains placed before
                ep, er = np.concatenate(P), np.concatenate(R)
                near = cKDTree(ep).query_ball_point(pos, rmax + float(er.max()))
                keep = np.array([all(np.hypot(*(pos[a] - ep[b])) >= rad[a] + er[b]
                                     for b in near[a]) for a in range(len(pos))], bool)
                pos, rad = pos[keep], rad[keep]
        else:
            bx = reg.box
            if reg.count is not None:
                n = reg.count
            else:
                # mean disc area pi E[d^2] / 4 (E[d^2] = (a^2 + a b + b^2) / 3 for d
                # uniform in [a, b]; the truncated or discrete distribution's otherwise)
                d2 = sizes.moment(dspec, 2)
                n = int(round(reg.fraction * (bx[2] - bx[0]) * (bx[3] - bx[1])
                              / (math.pi * d2 / 4.0)))
            dkey = ("particles.diameter" if reg.diameter is None
                    else f"particles.region[{k}].diameter")
            if n == 0 or 2.0 * rmax > min(bx[2] - bx[0], bx[3] - bx[1]):
                why = ("holds no grain" if n == 0 else "is narrower than the largest grain")
                problems.append(f"{file}: 'particles.region[{k}]': the {reg.fill} fill's box "
                                f"{list(bx)!r} m {why} of '{dkey}' = {dspec!r} m"
                                + (f" at fraction {reg.fraction:g}" if reg.count is None
                                   else "")
                                + "; use smaller grains (m) or a larger box")
                return None
            rad = _diameters(dspec, n, rng) / 2.0
            ep = np.concatenate(P) if P else np.zeros((0, 2))
            er = np.concatenate(R) if R else np.zeros(0)
            if reg.fill == "pour":
                from fvdem.particles.pour import pour_region
                pos = pour_region(bx, rad, ep, er, pcfg, domain, contact, time, rng, k,
                                  file, problems, report)
                if pos is None:
                    return None
            else:
                pos = random_fill(bx, rad, rng, ep, er)
            if pos is None:
                problems.append(f"{file}: 'particles.region[{k}]': cannot place {n} grains at "
                                "random without overlap in box "
                                f"{bx!r} m; lower 'count'/'fraction' or use fill = "
                                "\"pour\" (settled, dense) or \"hex\"")
                return None
        if len(pos) == 0:
            problems.append(f"{file}: 'particles.region[{k}]': box {reg.box!r} m holds no grain "
                            f"of diameter {2 * rmax:g} m")
            return None
        if report is not None:
            report.append(sizes.realised_line(f"particles.region[{k}]", dspec, 2.0 * rad))
        P.append(pos)
        V.append(np.tile(np.asarray(reg.velocity, float), (len(pos), 1)))
        R.append(rad)
        F.append(np.full(len(pos), reg.fixed))
        W.append(np.zeros(len(pos)))
    init = dict(position=np.concatenate(P) if P else np.zeros((0, 2)),
                velocity=np.concatenate(V) if V else np.zeros((0, 2)),
                radius=np.concatenate(R) if R else np.zeros(0),
                fixed=np.concatenate(F).astype(bool) if F else np.zeros(0, bool),
                angular_velocity=np.concatenate(W) if W else np.zeros(0))
    _check_initial(init, domain, pcfg, file, problems)
    return init


def _check_initial(init, domain, pcfg, file, problems):
    pos, r, fixed = init["position"], init["radius"], init["fixed"]
    if len(pos) == 0:
        problems.append(f"{file}: the case defines no grains")
        return
    x0, y0 = domain.origin
    lx, ly = domain.size
    tol = 1e-9 * max(lx, ly)
    b = domain.boundaries
    out = np.zeros(len(pos), bool)
    for axis, lo, length, per in ((0, x0, lx, b.left == "periodic"),
                                  (1, y0, ly, b.bottom == "periodic")):
        c = pos[:, axis]
        if per:  # a grain up to one period outside is wrapped in, as its image
            out |= (c < lo - length) | (c >= lo + 2.0 * length)
            w = np.where(out, c, lo + np.mod(c - lo, length))
            c[...] = np.where(w >= lo + length, lo, w)  # -1e-300 wraps to lo + length: to lo
        else:
            # a grain may overlap a spring wall as it may another grain (a settled bed
            # rests on the floor): by max_initial_overlap of its radius
            lo_side, hi_side = ("left", "right") if axis == 0 else ("bottom", "top")
            give = [pcfg.max_initial_overlap * r if getattr(b, s) == "wall" else 0.0
                    for s in (lo_side, hi_side)]
            out |= (c - r < lo - tol - give[0]) | (c + r > lo + length + tol + give[1])
    out &= ~fixed
    if out.any():
        i = int(np.flatnonzero(out)[0])
        problems.append(f"{file}: grain {i} at ({pos[i, 0]:.6g}, {pos[i, 1]:.6g}) m with radius "
                        f"{r[i]:.4g} m lies outside the domain [{x0:g}, {x0 + lx:g}] x "
                        f"[{y0:g}, {y0 + ly:g}] m ({int(out.sum())} grains outside; a spring "
                        "wall may be overlapped by 'particles.max_initial_overlap' = "
                        f"{pcfg.max_initial_overlap:g} of the radius"
                        + ("; a periodic side wraps grains up to one period outside)"
                           if "periodic" in (b.left, b.bottom) else ")"))
        return
    # periodic axes: the tree measures distances through the seam
    per = np.array([b.left == "periodic", b.bottom == "periodic"])
    span = np.array([lx, ly])
    lo = np.where(per, [x0, y0], pos.min(axis=0) - 1.0)
    box = np.where(per, span, pos.max(axis=0) - lo + 4.0 * float(r.max()) + 1.0)
    q = np.where(per, np.mod(pos - lo, box), pos - lo)
    q = np.where(per & (q >= box), 0.0, q)  # np.mod(-1e-300, L) rounds to L
    tree = cKDTree(q, boxsize=box)
    pairs = tree.query_pairs(2.0 * float(r.max()), output_type="ndarray")
    if len(pairs):
        i, j = pairs[:, 0], pairs[:, 1]
        dd = q[i] - q[j]
        dd = np.where(per, dd - box * np.round(dd / box), dd)
        d = np.linalg.norm(dd, axis=1)
        ov = (r[i] + r[j] - d) / np.minimum(r[i], r[j])
        ov[fixed[i] & fixed[j]] = 0.0  # walls of grains may touch each other
        k = int(np.argmax(ov))
        if ov[k] > pcfg.max_initial_overlap:
            problems.append(f"{file}: grains {i[k]} and {j[k]} overlap by {ov[k]:.3g} of the "
                            f"smaller radius at start; allowed 'particles.max_initial_overlap' = "
                            f"{pcfg.max_initial_overlap:g} "
                            f"({int((ov > pcfg.max_initial_overlap).sum())} pairs too close)")
