"""Slip-line yield surfaces of precompacts (Sec. 4.1, Figs. 7-8; Sec. 4.5, Fig. 12).

Each mechanism gives a limit locus in the local contact-pressure plane (p1, p2); the yield
surface is their inner envelope, taken along rays from the origin, and Eqs. 5-6 map it to
the macroscopic plane (Sigma1, Sigma2).  Because the contacts carry no tension, the rays
span only p1, p2 >= 0, so the axes Sigma1 = 0 and Sigma2 = 0 close the surface.

Mechanisms (contact 1: flat x1 = b1, half-width a1; contact 2: flat x2 = b2, half-width a2):

- A, B, C: Prandtl punch at contact 2, 1, both: p2 (p1) = (2 + pi) k;
- D: Hill's field between the opposing contacts 2 (centred fans, two-arc net, outer slip
  line through the centre O at 45 deg); p2 from horizontal equilibrium of the lateral
  block with contact 1: a straight line p2 = c0 + c1 p1;
- E: D with the roles of the contacts exchanged;
- F: neighbouring-contact interaction (the Fig. 6b construction on both contacts); for a
  block direction phi, the two outermost slip lines meet at right angles at a corner whose
  bisector has direction phi, and (p1, p2) follow from zero net force on the block;
- F1, F2 (not in the paper): F with one contact at rest, p1 = const, p2 = const (the
  slip-line analogue of the upper-bound F with one contact speed zero);
- Stage II (Fig. 12): G and H are D and E on the Stage II geometry; I and J the field
  of one contact against the free face of the adjacent square pore (the Stage II
  analogue of the Prandtl fields A and B: a straight line p2 = p_I, p1 = p_J); K the
  Fig. 6(c) hydrostatic state, where I and J cross (docs/analytical.md).

All pressures in units of sigma_Y.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.optimize import brentq, fsolve

from .geometry import (
    StageIGeometry,
    _check_range,
    closed_die_strain,
    hydrostatic_strain,
    stage1_geometry,
)
from .slipline import (
    K_SHEAR,
    alpha_angle,
    beta_line,
    boundary_force,
    prandtl_pressure,
    stage2_contact_ratio,
    stage2_field,
    stress_on_net,
    two_arc_net,
)

#: Net resolution used for yield surfaces (pressures to ~1e-4 sigma_Y, see the tests).
YS_INTERVALS = 48


# ---------------------------------------------------------------------------------------
# precompact geometries
# ---------------------------------------------------------------------------------------

def precompact_geometry(relative_density: float, path: str = "hydrostatic",
                        R0: float = 1.0) -> StageIGeometry:
    """Stage I geometry of a hydrostatic or closed-die (E1 = 0) precompact of density D."""
    D = float(_check_range("relative_density D", relative_density, np.pi / 4, 1.0))
    if path == "hydrostatic":
        E = float(hydrostatic_strain(D))
        return stage1_geometry(E, E, R0)
    if path == "closed-die":
        return stage1_geometry(0.0, float(closed_die_strain(D)), R0)
    raise ValueError("path must be 'hydrostatic' or 'closed-die'")


# ---------------------------------------------------------------------------------------
# mechanism D / E (and G / H): opposing contacts
# ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class OpposingContactLocus:
    """Straight limit locus p_punch = c0 + c1 * p_lateral of mechanism D (or E)."""

    c0: float
    c1: float
    fan_angle: float
    outer_line: np.ndarray  #: B -> D -> O, in the punch frame


def opposing_contact_locus(a_punch: float, b_punch: float, a_lat: float, b_lat: float,
                           n: int = YS_INTERVALS) -> OpposingContactLocus:
    """Mechanism D of Fig. 7(d) for the punch x2 = b_punch (half-width a_punch).

    The fan angle theta makes the outer beta-line of the two-arc net pass through the
    particle centre O (it then crosses both symmetry axes at 45 deg).  Horizontal force on
    the lateral block (bounded by B-D-O, the x2 = 0 symmetry line, the lateral contact and
    the free surface) from the slip line equals p_lat * a_lat.
    """
    def resid(t):
        _, pts = beta_line(a_punch, b_punch, t, t, n)
        return pts[-1, 1]

    lo, hi = 1e-3, 0.999 * np.pi
    theta = brentq(resid, lo, hi, xtol=1e-13)
    eta, pts = beta_line(a_punch, b_punch, theta, theta, n)
    poly = np.vstack([[a_punch, b_punch], pts])
    etas = np.concatenate([[0.0], eta])
    f0, slope = (f[0] for f in boundary_force(poly, theta, etas, np.array([b_lat, 0.0])))
    # f0 + slope pC = p_lat a_lat, p_punch = pC + k
    return OpposingContactLocus(c0=K_SHEAR - f0 / slope, c1=a_lat / slope,
                                fan_angle=theta, outer_line=poly)


# ---------------------------------------------------------------------------------------
# mechanism F: neighbouring contacts
# ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class NeighbourState:
    """Collapse state of mechanism F for one block direction phi."""

    phi: float  #: direction of the block motion / bisector of its corner (rad)
    p1: float
    p2: float
    theta1: float
    theta2: float
    corner: np.ndarray
    valid: bool  #: both boundaries reach the corner through the net (eta_E >= 0)


def _end_point(a, b, theta, eta_end, n):
    _, pts = beta_line(a, b, theta, max(eta_end, 0.0), n)
    return pts[-1]


def neighbour_state(geom: StageIGeometry, phi: float, guess=None,
                    n: int = YS_INTERVALS) -> NeighbourState:
    """Mechanism F (Fig. 7f) for block direction ``phi`` (rad, from the x1 axis).

    Contact-2 side: fan angle theta2 in the net of (a2, b2), boundary ends at
    eta = theta2 - phi where it is at 45 deg to phi; contact-1 side: the mirror
    construction with theta1 and pi/2 - phi.  The two ends must coincide (two equations
    for theta1, theta2); zero net force on the block then gives p1 and p2 (two equations).
    """
    a1, a2, b1, b2 = geom.a1, geom.a2, geom.b1, geom.b2
    half = 0.5 * np.pi

    def resid(t):
        t1, t2 = t
        e2 = _end_point(a2, b2, t2, t2 - phi, n)
        e1 = _end_point(a1, b1, t1, t1 - (half - phi), n)[::-1]
        return e2 - e1

    if guess is None:
        guess = (max(half - phi, 0.0) + 0.3, max(phi, 0.0) + 0.3)
    sol, info, ier, _ = fsolve(resid, guess, full_output=True, xtol=1e-12)
    t1, t2 = sol
    ok = ier == 1 and np.max(np.abs(resid(sol))) < 1e-9
    valid = bool(ok and t2 - phi >= -1e-9 and t1 - (half - phi) >= -1e-9)
    ref = np.array([b1, b2])

    def side(a, b, t, eta_end, mirror):
        eta, pts = beta_line(a, b, t, max(eta_end, 0.0), n)
        poly = np.vstack([[a, b], pts])
        return boundary_force(poly, t, np.concatenate([[0.0], eta]), ref, mirror)

    f2, g2 = side(a2, b2, t2, t2 - phi, False)
    f1, g1 = side(a1, b1, t1, t1 - (half - phi), True)
    # f1 + g1 pC1 + f2 + g2 pC2 = 0
    M = np.column_stack([g1, g2])
    pc1, pc2 = np.linalg.solve(M, -(f1 + f2))
    corner = _end_point(a2, b2, t2, t2 - phi, n)
    return NeighbourState(phi=phi, p1=pc1 + K_SHEAR, p2=pc2 + K_SHEAR, theta1=t1,
                          theta2=t2, corner=corner, valid=valid)


def neighbour_validity_range(geom: StageIGeometry, n: int = YS_INTERVALS):
    """Range [phi_min, phi_max] (rad) of block directions for which mechanism F exists.

    At phi_max the contact-2 boundary is the straight radius only (eta_E = 0, theta2 =
    phi); at phi_min the same holds on the contact-1 side.  Each end is solved directly.
    """
    a1, a2, b1, b2 = geom.a1, geom.a2, geom.b1, geom.b2
    half = 0.5 * np.pi

    def end_hi(x):
        t1, ph = x
        d2 = np.array([a2, b2]) + a2 * np.sqrt(2) * np.array(
            [np.cos(ph - 0.75 * np.pi), np.sin(ph - 0.75 * np.pi)])
        e1 = _end_point(a1, b1, t1, t1 - (half - ph), n)[::-1]
        return d2 - e1

    def end_lo(x):
        t2, ph = x
        q = half - ph
        d1 = (np.array([a1, b1]) + a1 * np.sqrt(2) * np.array(
            [np.cos(q - 0.75 * np.pi), np.sin(q - 0.75 * np.pi)]))[::-1]
        e2 = _end_point(a2, b2, t2, t2 - ph, n)
        return e2 - d1

    h = neighbour_state(geom, 0.25 * np.pi, None, n)  # start from the symmetric-ish state
    s_hi = fsolve(end_hi, (h.theta1, 0.25 * np.pi), xtol=1e-12)
    s_lo = fsolve(end_lo, (h.theta2, 0.25 * np.pi), xtol=1e-12)
    if max(np.max(np.abs(end_hi(s_hi))), np.max(np.abs(end_lo(s_lo)))) > 1e-8:
        raise ValueError("mechanism F: validity range not found for this geometry")
    lo, hi = sorted((float(s_lo[1]), float(s_hi[1])))
    return lo, hi


def corner_polar_angle(state: NeighbourState) -> float:
    """Polar angle (rad) of the block corner E seen from the particle centre O."""
    return float(np.arctan2(state.corner[1], state.corner[0]))


def neighbour_locus(geom: StageIGeometry, num: int = 13, n: int = YS_INTERVALS):
    """Mechanism F limit locus: arrays (phi, p1, p2) over its validity range."""
    lo, hi = neighbour_validity_range(geom, n)
    phis = np.linspace(lo, hi, num)
    out = []
    for ph in phis:
        # the default guess lies inside the valid region; guesses carried over from the
        # range ends can fall where the boundary is clamped (eta_E < 0) and find spurious
        # roots, so they are not propagated
        st = neighbour_state(geom, ph, None, n)
        out.append((ph, st.p1, st.p2))
    return np.array(out).T


@dataclass(frozen=True)
class OneSidedNeighbourField:
    """Mechanism F with one contact at rest: the indenting contact's collapse pressure.

    Lengths in the frame of the indenting contact (its flat is x2 = b_punch); the other
    contact's corner is at (b_other, a_other).
    """

    pressure: float  #: p / sigma_Y on the indenting contact, whatever the other carries
    fan_angle: float  #: theta of the centred fan at the indenting contact's corner B
    eta_end: float  #: where the block corner E lies on the beta-line xi = theta
    corner: np.ndarray  #: E
    boundary: np.ndarray  #: block boundary B -> D -> E -> other contact's corner


def _one_sided_pieces(a, b, other, theta, eta_end, n):
    """Block boundary and the force on the block, f0 + g p_C (see one_sided_...)."""
    eta, pts = beta_line(a, b, theta, eta_end, n)
    poly = np.vstack([[a, b], pts])
    ref = 10.0 * np.array([other[0], b])  # far out in the pore: the block's side
    # the net part, then the straight alpha-line E -> corner at the constant state of E
    f0, g = boundary_force(poly, theta, np.concatenate([[0.0], eta]), ref)
    s0, s_g = boundary_force(np.vstack([pts[-1], other]), theta, np.full(2, eta_end), ref)
    return poly, f0 + s0, g + s_g


def _corner_eta(a, b, other, theta, n):
    """eta on the beta-line xi = theta where the alpha-line through it points at ``other``.

    One net per call: the line's nodes are splined and the root found on the spline.
    """
    _, eta, X = two_arc_net(a, b, theta, n=n)
    line = [CubicSpline(eta, X[-1, :, k]) for k in (0, 1)]

    def resid(e):
        ph = alpha_angle(theta, e)
        return (other[0] - line[0](e)) * np.sin(ph) - (other[1] - line[1](e)) * np.cos(ph)

    r = resid(eta)
    hit = np.nonzero(np.sign(r[:-1]) * np.sign(r[1:]) <= 0)[0]
    if hit.size == 0:
        return None
    i = hit[0]
    return brentq(resid, eta[i], eta[i + 1], xtol=1e-13) if r[i] != 0 else float(eta[i])


def one_sided_neighbour_field(geom: StageIGeometry, active: int,
                              n: int = YS_INTERVALS) -> OneSidedNeighbourField | None:
    """Mechanism F with the other contact at rest (an addition to the paper's list).

    Only contact ``active`` (1 or 2) indents; the other contact is part of the stationary
    rigid core.  The field of the indenting contact is that of Fig. 6(b): dead zone, fan
    of angle theta at its corner B, Hill's two-arc net; the extruded block is bounded by
    the beta-line B -> D -> E and by the alpha-line through E, which leaves the net there
    and runs straight (both sides rigid: block and core) to the corner of the resting
    contact.  The block translates along that straight line, sliding on the core, so the
    line carries the constant mean stress of E.  theta and the point E follow from the
    line passing through the other corner and from the two components of zero net force
    on the block, which also give p; p of the resting contact does no work, so the locus
    is the straight line p_active = const (the slip-line analogue of the upper-bound
    mode F with one contact speed zero, see upper_bound.py).

    Returns None when no such field exists for this geometry (e.g. a tiny resting
    contact).  Checked: the core's shear on the straight line opposes the block's motion
    (positive dissipation) and E lies inside the particle.
    """
    if active == 2:
        a, b, other = geom.a2, geom.b2, np.array([geom.b1, geom.a1])
    elif active == 1:
        a, b, other = geom.a1, geom.b1, np.array([geom.b2, geom.a2])
    else:
        raise ValueError(f"active = {active!r}: the indenting contact must be 1 or 2")
    if a <= 0 or other[1] <= 0:
        return None

    def resid(theta):
        e = _corner_eta(a, b, other, theta, n)
        if e is None:
            return np.nan, None
        _, f0, g = _one_sided_pieces(a, b, other, theta, e, n)
        return (f0[0] * g[1] - f0[1] * g[0]) / np.hypot(*g), e

    thetas = np.radians(np.arange(10.0, 120.1, 2.5))
    vals = np.array([resid(t)[0] for t in thetas])
    ok = np.isfinite(vals[:-1]) & np.isfinite(vals[1:]) & (vals[:-1] < 0) & (vals[1:] >= 0)
    if not np.any(ok):
        return None
    i = int(np.nonzero(ok)[0][0])
    theta = brentq(lambda t: resid(t)[0], thetas[i], thetas[i + 1], xtol=1e-12)
    e = resid(theta)[1]
    poly, f0, g = _one_sided_pieces(a, b, other, theta, e, n)
    pc = -float(f0 @ g) / float(g @ g)
    E = poly[-1]
    # admissibility: E inside the particle (below the free arc), shear opposing sliding
    if np.hypot(*E) >= np.hypot(a, b) or E[0] <= 0 or E[1] <= 0:
        return None
    t = (other - E) / np.linalg.norm(other - E)
    nrm = np.array([t[1], -t[0]])
    if nrm @ E > 0:
        nrm = -nrm  # outward from the block, towards the core
    p_end = pc - 2 * K_SHEAR * (theta + e)
    shear = stress_on_net(np.array(p_end), np.array(alpha_angle(theta, e))) @ nrm @ t
    if shear >= 0:
        return None
    return OneSidedNeighbourField(pressure=pc + K_SHEAR, fan_angle=float(theta),
                                  eta_end=float(e), corner=E.copy(),
                                  boundary=np.vstack([poly, other]))


# ---------------------------------------------------------------------------------------
# envelopes
# ---------------------------------------------------------------------------------------

def _ray_line(chi, c0, c1, swap=False):
    """Radius at which the ray (cos chi, sin chi) meets p_y = c0 + c1 p_x (x = 1, y = 2)."""
    cx, cy = np.cos(chi), np.sin(chi)
    if swap:
        cx, cy = cy, cx
    den = cy - c1 * cx
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = np.where(den > 1e-14, c0 / den, np.inf)
    return np.where(lam > 0, lam, np.inf)


def _ray_curve(chi, p1, p2):
    """Radius at which rays meet a polyline (p1, p2) (inf where they miss it)."""
    ang = np.atleast_1d(np.arctan2(p2, p1))
    rad = np.atleast_1d(np.hypot(p1, p2))
    if ang.size == 1:  # a single collapse state (field K): only its own ray
        return np.where(np.abs(chi - ang[0]) < 1e-9, rad[0], np.inf)
    order = np.argsort(ang)
    ang, rad = ang[order], rad[order]
    lam = np.interp(chi, ang, rad, left=np.inf, right=np.inf)
    return lam


@dataclass(frozen=True)
class YieldSurface:
    """A yield surface in local (p1, p2) and macroscopic (Sigma1, Sigma2) form."""

    chi: np.ndarray  #: ray angles in the (p1, p2) plane
    p1: np.ndarray
    p2: np.ndarray
    mechanism: np.ndarray  #: letter of the operative mechanism on each ray
    sigma1: np.ndarray  #: Eq. 5
    sigma2: np.ndarray  #: Eq. 6
    loci: dict  #: the individual mechanism loci


def macroscopic_stress(geom, p1, p2):
    """Eqs. 5-6: Sigma1 = -(a1/b2) p1, Sigma2 = -(a2/b1) p2."""
    return -(geom.a1 / geom.b2) * np.asarray(p1), -(geom.a2 / geom.b1) * np.asarray(p2)


def _envelope(geom, lines, curves, num):
    chi = np.linspace(0.0, 0.5 * np.pi, num)
    names, radii = [], []
    for name, (c0, c1, swap) in lines.items():
        names.append(name)
        radii.append(_ray_line(chi, c0, c1, swap))
    for name, (q1, q2) in curves.items():
        names.append(name)
        radii.append(_ray_curve(chi, q1, q2))
    radii = np.array(radii)
    idx = np.argmin(radii, axis=0)
    lam = radii[idx, np.arange(chi.size)]
    p1, p2 = lam * np.cos(chi), lam * np.sin(chi)
    s1, s2 = macroscopic_stress(geom, p1, p2)
    return YieldSurface(chi=chi, p1=p1, p2=p2, mechanism=np.array(names)[idx], sigma1=s1,
                        sigma2=s2, loci={"lines": lines, "curves": curves})


def slipline_yield_surface_stage1(geom: StageIGeometry, num: int = 181,
                                  n: int = YS_INTERVALS) -> YieldSurface:
    """Stage I slip-line yield surface: inner envelope of mechanisms A-F (Sec. 4.1)."""
    P = prandtl_pressure()
    lines = {"A": (P, 0.0, False), "B": (P, 0.0, True)}
    d = opposing_contact_locus(geom.a2, geom.b2, geom.a1, geom.b1, n)
    e = opposing_contact_locus(geom.a1, geom.b1, geom.a2, geom.b2, n)
    lines["D"] = (d.c0, d.c1, False)
    lines["E"] = (e.c0, e.c1, True)
    for name, active in (("F2", 2), ("F1", 1)):
        one = one_sided_neighbour_field(geom, active, n)
        if one is not None:
            lines[name] = (one.pressure, 0.0, active == 1)
    curves = {}
    try:
        _, q1, q2 = neighbour_locus(geom, n=n)
        curves["F"] = (q1, q2)
    except (ValueError, np.linalg.LinAlgError):  # pragma: no cover - F absent
        pass
    return _envelope(geom, lines, curves, num)


@dataclass(frozen=True)
class PoreContactField:
    """Field I (or J) of Fig. 12: one contact against the free face of the adjacent pore."""

    wedge_angle: float  #: material angle at the contact corner P between contact and face
    fan_angle: float  #: psi = wedge_angle - pi/2 (rad), the angle of the fan at P
    face_length: float  #: |PP'|, the free face of the pore from P to the other contact
    edge_pressure: float  #: p / sigma_Y on the outer part PQ of the contact, 2k(1 + psi)
    pressure: float  #: mean p / sigma_Y on the contact


def pore_contact_field(a_punch: float, b_punch: float, a_other: float,
                       b_other: float) -> PoreContactField:
    """Mechanism I (J) of Fig. 12 for the contact x2 = b_punch of half-width a_punch.

    Stage II geometry (Sec. 2.2, Eq. 11): the pore face runs from the contact corner
    P = (a_punch, b_punch) to the corner P' = (b_other, a_other) of the other contact and
    is stress-free.  Reconstruction (docs/analytical.md): the punching contact's half of
    the Fig. 6(c) field (``slipline.stage2_field``) with the other contact at rest: the
    uniform triangle on the face (p = k) attached to the pore, the fan at P of angle
    psi = gamma - pi/2 (gamma the material angle at P: 3 pi/4 for the square pore), the
    uniform triangle PHQ (2k(1 + psi) on PQ) and the plastic strip that reaches the
    contact centre at 45 deg, outside the rigid core that carries the resting contact.
    Its mean pressure is that of the Fig. 6(c) field, independent of the other contact's
    load, so I is the line p2 = const (J: p1 = const), the Stage II analogues of the
    Prandtl lines A and B; they cross at K.  Needs a >= |PP'| = s.  Only the hydrostatic
    Stage II geometry (a1 = a2, b1 = b2) is covered, the one Sec. 4.5 probes.
    """
    for name, v in (("a_punch", a_punch), ("b_punch", b_punch), ("a_other", a_other),
                    ("b_other", b_other)):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a positive finite length, got {v}")
    if a_punch >= b_other or a_other >= b_punch:
        raise ValueError("a_punch must be < b_other and a_other < b_punch (the pore "
                         "face must have positive length)")
    if abs(a_punch / b_punch - a_other / b_other) > 1e-12 or abs(b_punch - b_other) > 1e-12 * b_punch:
        raise ValueError("pore_contact_field covers the hydrostatic Stage II geometry only "
                         "(a_punch = a_other, b_punch = b_other)")
    face = np.array([b_other - a_punch, a_other - b_punch])  # from P to P'
    face_len = float(np.hypot(*face))
    if a_punch < face_len - 1e-12:
        raise ValueError(f"a_punch = {a_punch} is shorter than the pore face {face_len:.6f}:"
                         " the field of Fig. 12 (I, J) does not fit")
    # material angle at P, from the contact direction (-1, 0) clockwise to the face
    gamma = float(np.pi - np.arctan2(-face[1], face[0]))
    psi = gamma - 0.5 * np.pi
    return PoreContactField(wedge_angle=gamma, fan_angle=psi, face_length=face_len,
                            edge_pressure=2.0 * K_SHEAR * (1.0 + psi),
                            pressure=stage2_field(a_punch / b_punch).pressure)


def slipline_yield_surface_stage2(relative_density: float, num: int = 181,
                                  n: int = YS_INTERVALS) -> YieldSurface:
    """Stage II hydrostatic precompact (Sec. 4.5, Fig. 12): envelope of G, H, I, J and K.

    Geometry: a1 = a2 = a, b1 = b2 = b with a/b from Eq. 14 (b = 1).  G (H): mechanism D
    (E) on this geometry, p2 = c0 + c1 p1; I (J): the pore-contact field on contact 2
    (1), p2 = p_I (p1 = p_J); K: the Fig. 6(c) state p1 = p2 = p_K, a single collapse state
    on the hydrostatic ray.  Rays span p1, p2 >= 0 (cohesionless contacts).
    """
    r = stage2_contact_ratio(relative_density)
    geom = StageIGeometry(a1=r, a2=r, b1=1.0, b2=1.0, R=float("nan"), R0=float("nan"))
    pk = stage2_field(r).pressure
    g = opposing_contact_locus(r, 1.0, r, 1.0, n)
    pi_ = pore_contact_field(r, 1.0, r, 1.0).pressure
    lines = {"G": (g.c0, g.c1, False), "H": (g.c0, g.c1, True),
             "I": (pi_, 0.0, False), "J": (pi_, 0.0, True)}
    kcurve = (np.array([pk]), np.array([pk]))
    surf = _envelope(geom, lines, {"K": kcurve}, num)
    # on the hydrostatic ray I, J and K give the same state (I and J cross at K); label
    # it K, the field the paper associates with hydrostatic straining
    lam = np.hypot(surf.p1, surf.p2)
    at_k = _ray_curve(surf.chi, *kcurve) <= lam * (1 + 1e-12)
    mech = np.where(at_k, "K", surf.mechanism)
    return YieldSurface(chi=surf.chi, p1=surf.p1, p2=surf.p2, mechanism=mech,
                        sigma1=surf.sigma1, sigma2=surf.sigma2, loci=surf.loci)
