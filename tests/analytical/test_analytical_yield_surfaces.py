"""Slip-line yield surfaces (Sec. 4.1, Figs. 7-8) and upper bounds (Sec. 4.2, Fig. 10)."""

import numpy as np
import pytest

from compaction.analytical import slipline as sl
from compaction.analytical import upper_bound as ub
from compaction.analytical import yield_surfaces as ys


@pytest.fixture(scope="module")
def surfaces():
    out = {}
    for path in ("hydrostatic", "closed-die"):
        for D in (0.8, 0.85):
            g = ys.precompact_geometry(D, path)
            out[path, D] = (g, ys.slipline_yield_surface_stage1(g, num=61),
                            ub.upper_bound_yield_surface(g, num=61))
    return out


def test_mechanism_D_outer_line_through_centre():
    g = ys.precompact_geometry(0.85)
    d = ys.opposing_contact_locus(g.a2, g.b2, g.a1, g.b1)
    assert np.allclose(d.outer_line[-1], 0.0, atol=1e-9)
    # lateral pressure holds the block in: p2 grows with p1
    assert d.c1 > 0


def test_mechanism_F_symmetric_state_is_the_interaction_field():
    # two independent codes (1D symmetric solve, 2D general solve) at two resolutions:
    # agreement to 1e-3 sigma_Y (the 48-interval net error is ~5e-5)
    g = ys.precompact_geometry(0.85)
    st = ys.neighbour_state(g, np.pi / 4)
    p = sl.interaction_pressure(g.a1 / g.b1)
    assert st.p1 == pytest.approx(p, abs=1e-3)
    assert st.p2 == pytest.approx(p, abs=1e-3)


def test_mechanism_F_validity_range_hydrostatic_085():
    # Paper: F valid for 33 <= phi <= 57 deg at hydrostatic D = 0.85; the angle phi of
    # the missing Fig. 7(f) is not defined in the text.  Taking phi as the polar angle of
    # the block corner E seen from O, the reconstruction gives [30.1, 59.9] deg (the range
    # of block directions is [40.8, 49.2] deg).  Tolerance 3.5 deg: the gap is the
    # reconstruction's, documented in docs/analytical.md.
    g = ys.precompact_geometry(0.85)
    lo, hi = ys.neighbour_validity_range(g)
    a_lo = np.degrees(ys.corner_polar_angle(ys.neighbour_state(g, hi)))
    a_hi = np.degrees(ys.corner_polar_angle(ys.neighbour_state(g, lo)))
    assert a_lo == pytest.approx(33.0, abs=3.5)
    assert a_hi == pytest.approx(57.0, abs=3.5)
    assert a_lo + a_hi == pytest.approx(90.0, abs=1e-6)  # hydrostatic symmetry


def test_hydrostatic_surface_is_symmetric(surfaces):
    _, s, _ = surfaces["hydrostatic", 0.85]
    assert np.allclose(s.p1, s.p2[::-1], atol=1e-9)


def test_no_tension_boundaries(surfaces):
    for _, s, u in surfaces.values():
        for surf in (s, u):
            assert np.all(surf.sigma1 <= 1e-15) and np.all(surf.sigma2 <= 1e-15)
            assert abs(surf.sigma2[0]) < 1e-15 and abs(surf.sigma1[-1]) < 1e-15  # on the axes


def test_closed_die_operative_mechanisms(surfaces):
    # Sec. 6.1: at D = 0.8 the closed-die surface consists of mechanisms D and B only; at
    # 0.85 E appears at large p1/p2.  Where the paper has B (Prandtl on the small contact
    # 1) at large p1 and p2, our one-sided interaction field F1 (contact 1 indents, the
    # extruded block slides on the corner of the resting contact 2) is the lower, so it
    # takes B's place (docs/analytical.md, "Mechanism F with one contact at rest")
    _, s80, _ = surfaces["closed-die", 0.8]
    assert set(s80.mechanism) == {"B", "D"}
    _, s85, _ = surfaces["closed-die", 0.85]
    assert {"D", "E", "F1"} <= set(s85.mechanism)
    assert s85.mechanism[0] == "E"
    g = ys.precompact_geometry(0.85, "closed-die")
    assert ys.one_sided_neighbour_field(g, 1).pressure < sl.prandtl_pressure()


def test_closed_die_surface_elongated_along_straining(surfaces):
    # closed-die along x2: the surface reaches further along Sigma2 than along Sigma1; a
    # hydrostatic precompact is symmetric.  20 % is well clear of the round-off.
    for D in (0.8, 0.85):
        _, s, _ = surfaces["closed-die", D]
        assert np.min(s.sigma2) < 1.2 * np.min(s.sigma1)
        _, h, _ = surfaces["hydrostatic", D]
        assert np.min(h.sigma2) == pytest.approx(np.min(h.sigma1), rel=1e-9)


def test_isolated_contact_upper_bound():
    # Sec. 4.2: 3.27 sigma_Y (two decimals); the optimum depth |bd| = sqrt(2) a
    p, depth = ub.isolated_contact_ub()
    assert p == pytest.approx(3.27, abs=0.005)
    assert depth == pytest.approx(np.sqrt(2), abs=1e-5)
    assert p > sl.prandtl_pressure()  # an upper bound on the exact punch


@pytest.mark.parametrize("path", ["hydrostatic", "closed-die"])
def test_upper_bound_encloses_slipline_D080(surfaces, path):
    # Sec. 4.2: the upper-bound surface encloses the slip-line one (ray by ray)
    _, s, u = surfaces[path, 0.8]
    assert np.all(np.hypot(u.p1, u.p2) >= np.hypot(s.p1, s.p2) * (1 - 1e-9))


@pytest.mark.parametrize("path", ["hydrostatic", "closed-die"])
def test_upper_bound_encloses_slipline_D085(surfaces, path):
    # at D = 0.85 the envelope near the hydrostatic ray is the one-sided interaction
    # fields F1, F2 (2.105 sigma_Y hydrostatic) inside the upper bound's one-sided mode
    # F (2.153); the margin is 1-3 %, far above the 1e-4 error of the 48-interval net
    _, s, u = surfaces[path, 0.85]
    assert np.all(np.hypot(u.p1, u.p2) >= np.hypot(s.p1, s.p2) * (1 - 1e-9))


def test_one_sided_F_is_the_interaction_field_at_its_limit():
    # At a/b = sqrt(2) - 1 the Fig. 6(b) field has theta = pi/4 and its two block
    # boundaries are straight radii meeting on the diagonal: the contact-1 boundary is
    # then exactly a straight line from E to the resting corner, so the one-sided field
    # (contact 1 at rest) and the two-sided one are the same field.  Two codes (different
    # root finding, different boundary) must agree to the net error (1e-3 sigma_Y).
    from compaction.analytical.geometry import StageIGeometry

    r = sl.interaction_limit_ratio() - 1e-6
    g = StageIGeometry(a1=r, a2=r, b1=1.0, b2=1.0, R=np.hypot(r, 1.0), R0=float("nan"))
    one = ys.one_sided_neighbour_field(g, 2)
    assert one.pressure == pytest.approx(sl.interaction_pressure(r), abs=1e-3)
    assert one.fan_angle == pytest.approx(0.25 * np.pi, abs=1e-2)
    # hydrostatic symmetry: contact 1 indenting against contact 2 gives the same
    assert ys.one_sided_neighbour_field(g, 1).pressure == pytest.approx(one.pressure, rel=1e-9)


def test_one_sided_F_converges_with_the_net():
    # 48 intervals (used for the surfaces) against 160: below 1e-3 sigma_Y
    g = ys.precompact_geometry(0.85)
    p48 = ys.one_sided_neighbour_field(g, 2).pressure
    p160 = ys.one_sided_neighbour_field(g, 2, n=160).pressure
    assert p48 == pytest.approx(p160, abs=1e-3)
    with pytest.raises(ValueError, match="active"):
        ys.one_sided_neighbour_field(g, 3)


def test_slipline_surface_has_vertex_at_hydrostatic_loading_point(surfaces):
    # With F1, F2 in the family the hydrostatic D = 0.85 surface is the square
    # max(p1, p2) = 2.105 with its corner cut by the two-sided F only within a fraction of
    # a degree: a vertex at the loading point, as the paper's FE surface has (its
    # slip-line surface, without F1/F2, was smooth there).  The tangent turns by > 45 deg
    # between rays 2 deg either side of the hydrostatic ray; a smooth curve sampled at
    # 1.5 deg would turn by a few degrees.
    _, s, _ = surfaces["hydrostatic", 0.85]
    mid = np.argmin(np.abs(s.chi - np.pi / 4))
    t_in = np.array([s.sigma1[mid - 1] - s.sigma1[mid - 2], s.sigma2[mid - 1] - s.sigma2[mid - 2]])
    t_out = np.array([s.sigma1[mid + 2] - s.sigma1[mid + 1], s.sigma2[mid + 2] - s.sigma2[mid + 1]])
    cosang = t_in @ t_out / (np.linalg.norm(t_in) * np.linalg.norm(t_out))
    assert np.degrees(np.arccos(np.clip(cosang, -1, 1))) > 45.0
    assert s.mechanism[mid - 2] == "F1" and s.mechanism[mid + 2] == "F2"


def test_upper_bound_D_above_slipline_D():
    # each rigid-block D mechanism bounds Hill's slip-line field D from above
    g = ys.precompact_geometry(0.85)
    d = ys.opposing_contact_locus(g.a2, g.b2, g.a1, g.b1)
    m = ub.opposing_mechanism(g.a2, g.b2, g.a1, np.linspace(0.05, 1.5, 200))
    p1 = np.linspace(0, 2.5, 11)
    ub_p2 = np.min(m.q0[m.valid, None] + m.q1[m.valid, None] * p1[None, :], axis=0)
    assert np.all(ub_p2 >= d.c0 + d.c1 * p1)


@pytest.fixture(scope="module")
def stage2_surfaces():
    # 181 rays: the hydrostatic ray chi = 45 deg is sampled exactly (index 90)
    return {D: ys.slipline_yield_surface_stage2(D, num=181) for D in (0.95, 0.98)}


def test_pore_contact_field_I_J():
    # I/J on the square pore: material angle 3 pi/4 at the contact corner, fan angle pi/4,
    # p = 2k(1 + pi/4): the die-at-a-wedge-edge result, equal to the K pressure (round-off)
    r = sl.stage2_contact_ratio(0.95)
    f = ys.pore_contact_field(r, 1.0, r, 1.0)
    assert f.wedge_angle == pytest.approx(0.75 * np.pi, abs=1e-12)
    assert f.fan_angle == pytest.approx(0.25 * np.pi, abs=1e-12)
    assert f.pressure == pytest.approx(sl.stage2_field(r).pressure, rel=1e-12)
    # the triangles fit only if the contact is at least the face length (a >= s)
    assert f.face_length == pytest.approx(np.sqrt(2) * (1 - r), rel=1e-12)
    with pytest.raises(ValueError, match="a_punch"):
        ys.pore_contact_field(0.5, 1.0, 0.5, 1.0)
    with pytest.raises(ValueError, match="a_punch must be a positive"):
        ys.pore_contact_field(-0.1, 1.0, 0.5, 1.0)
    with pytest.raises(ValueError, match="b_other"):  # no pore face left
        ys.pore_contact_field(0.5, 1.0, 0.5, 0.4)


@pytest.mark.parametrize("D", [0.95, 0.98])
def test_stage2_surface_built_from_G_to_K(stage2_surfaces, D):
    s = stage2_surfaces[D]
    assert set(s.mechanism) == {"G", "H", "I", "J", "K"}
    mid = np.argmin(np.abs(s.chi - np.pi / 4))
    assert s.mechanism[mid] == "K"
    r = sl.stage2_contact_ratio(D)
    assert s.sigma1[mid] == pytest.approx(-r * sl.stage2_field(r).pressure, rel=1e-12)
    # hydrostatic symmetry of the precompact (a1 = a2): mirror image in Sigma1 = Sigma2
    assert np.allclose(s.sigma1, s.sigma2[::-1], atol=1e-12)


@pytest.mark.parametrize("D", [0.95, 0.98])
def test_stage2_surface_closed_and_convex(stage2_surfaces, D):
    s = stage2_surfaces[D]
    assert np.all(np.isfinite(s.sigma1)) and np.all(np.isfinite(s.sigma2))
    # closed by the no-tension axes: the end rays land on Sigma2 = 0 and Sigma1 = 0
    assert abs(s.sigma2[0]) < 1e-15 and abs(s.sigma1[-1]) < 1e-15
    # the region bounded by the axes and the surface is convex: walking the polygon
    # origin -> surface -> origin every turn has the same sign.  Each mechanism is a
    # straight line sampled by rays, so collinear turns are round-off (1e-12 of |Sigma|^2)
    x = np.concatenate([[0.0], s.sigma1, [0.0]])
    y = np.concatenate([[0.0], s.sigma2, [0.0]])
    e = np.diff(np.column_stack([x, y]), axis=0)
    e = e[np.hypot(*e.T) > 1e-14]
    cross = e[:-1, 0] * e[1:, 1] - e[:-1, 1] * e[1:, 0]
    scale = np.max(x**2 + y**2)
    assert np.all(cross <= 1e-12 * scale) or np.all(cross >= -1e-12 * scale)


@pytest.mark.parametrize("D", [0.95, 0.98])
def test_stage2_surface_has_vertex_on_hydrostatic_axis(stage2_surfaces, D):
    # Sec. 4.5: the slip-line (and FE) surfaces have a corner at the loading point on the
    # hydrostatic axis.  The tangent turns by the angle between the J and I lines (90 deg
    # in (Sigma1, Sigma2)); a smooth curve sampled every 0.5 deg would turn by O(1 deg), so
    # > 45 deg identifies a vertex.
    s = stage2_surfaces[D]
    mid = np.argmin(np.abs(s.chi - np.pi / 4))
    t_in = np.array([s.sigma1[mid] - s.sigma1[mid - 1], s.sigma2[mid] - s.sigma2[mid - 1]])
    t_out = np.array([s.sigma1[mid + 1] - s.sigma1[mid], s.sigma2[mid + 1] - s.sigma2[mid]])
    cosang = t_in @ t_out / (np.linalg.norm(t_in) * np.linalg.norm(t_out))
    assert np.degrees(np.arccos(np.clip(cosang, -1, 1))) > 45.0
    # elsewhere the same rays turn by less than a degree (straight G, H, I, J lines)
    e = np.diff(np.column_stack([s.sigma1, s.sigma2]), axis=0)
    ang = np.unwrap(np.arctan2(e[:, 1], e[:, 0]))
    turns = np.abs(np.diff(ang))
    turns[mid - 1] = 0.0
    corners = np.nonzero(np.degrees(turns) > 1.0)[0]
    assert corners.size <= 4  # the G/J, I/H joints (one ray each side at most)


@pytest.mark.parametrize("D", [0.95, 0.98])
def test_stage2_surface_inside_gurson(stage2_surfaces, D):
    # Sec. 4.5: Gurson's Eq. 31 is "significantly stronger".  Every slip-line point lies
    # strictly inside (Phi_g < 0) and Gurson's surface is at least 5 % further out along
    # each ray from the origin (the reconstruction gives >= 10 %); 5 % is "significant"
    # against the 1e-4 sigma_Y error of the 48-interval net.
    from scipy.optimize import brentq

    from compaction.analytical import gurson

    s = stage2_surfaces[D]
    assert np.all(gurson.gurson_yield_function(s.sigma1, s.sigma2, D) < 0)
    for x, y in zip(s.sigma1[::10], s.sigma2[::10]):
        L = np.hypot(x, y)
        lam = brentq(lambda t: gurson.gurson_yield_function(t * x / L, t * y / L, D),
                     1e-9, 10.0)
        assert lam > 1.05 * L
    with pytest.raises(ValueError, match="relative_density"):
        ys.slipline_yield_surface_stage2(0.3)


def test_eq16_minimised_over_phi_bounds_hill_field():
    # Eq. 16 at fixed p1, minimised over phi: above the slip-line D line (an upper bound on
    # the same mode), and the minimum is interior to the scanned range
    g = ys.precompact_geometry(0.85)
    d = ys.opposing_contact_locus(g.a2, g.b2, g.a1, g.b1)
    for p1 in (0.0, 1.0, 2.0):
        p2, phi = ub.opposing_contact_ub(g.a2, g.b2, g.a1, p1)
        assert p2 >= d.c0 + d.c1 * p1
        assert 0.05 < phi < 0.5 * np.pi - 0.05


def test_eq17_minimised_bounds_the_interaction_state():
    # Eq. 17 minimised over (phi, l) and the speed ratio at the hydrostatic slip-line state
    # p1 = f(a/b): the upper bound on p2 must not fall below the slip-line p2 = f(a/b)
    g = ys.precompact_geometry(0.85)
    f = sl.interaction_pressure(g.a1 / g.b1)
    p2, d, psi = ub.neighbour_contact_ub(g, f)
    assert p2 >= f
    assert 0 < psi <= 0.5 * np.pi
