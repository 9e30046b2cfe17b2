"""Hexagonal array (Sec. 3.3, Fig. 5b): geometry, interaction and Stage II fields."""

import numpy as np
import pytest

from compaction import figures as figs
from compaction.analytical import geometry as geo
from compaction.analytical import hexagonal as hx
from compaction.analytical import slipline as sl

K = sl.K_SHEAR


def test_initial_density_is_the_papers():
    # Sec. 1: D0 = 0.9068 for the hexagonal array (printed truncated; pi/(2 sqrt 3) = 0.90690)
    assert hx.relative_density_stage1(0.0) == pytest.approx(hx.D0_HEXAGONAL, abs=1e-15)
    assert hx.D0_HEXAGONAL == pytest.approx(0.9068, abs=1.5e-4)


@pytest.mark.parametrize("r", [0.05, 0.15, 0.268])
def test_stage1_density_is_area_of_the_clipped_disc(r):
    # independent check: shoelace area of the disc of radius R = b sqrt(1 + r^2) clipped by
    # six flats at distance b, divided by the hexagonal cell 2 sqrt(3) b^2; the polygon of
    # 60000 sides is exact to ~1e-8
    t = np.linspace(0.0, 2 * np.pi, 60001)[:-1]
    R = np.hypot(1.0, r)
    normals = np.arange(6) * np.pi / 3 + np.pi / 6
    dist = np.min(np.where(np.cos(t[:, None] - normals) > 1e-12,
                           1.0 / np.cos(t[:, None] - normals), np.inf), axis=1)
    rad = np.minimum(R, dist)
    x, y = rad * np.cos(t), rad * np.sin(t)
    area = 0.5 * abs(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    assert hx.relative_density_stage1(r) == pytest.approx(area / (2 * np.sqrt(3)), abs=1e-7)


def test_interaction_limit_closed_forms():
    # With neighbouring contacts 60 deg apart the Fig. 6(b) construction ends where its
    # fan angle is pi/3 and the boundary is the straight radius at 45 deg to the axis:
    # a/b = tan(15 deg) = 2 - sqrt(3), p = 2k(1 + pi/3), the counterparts of the square
    # array's tan(22.5 deg) = sqrt(2) - 1 and 2k(1 + pi/4).  Computed by root finding on
    # the net, so these are checks, to the 1e-9 of the root and 1e-6 of the net.
    h = hx.HALF_ANGLE
    assert sl.interaction_limit_ratio(h) == pytest.approx(2 - np.sqrt(3), abs=1e-9)
    assert sl.interaction_limit_ratio() == pytest.approx(np.sqrt(2) - 1, abs=1e-9)
    lim = sl.interaction_field(sl.interaction_limit_ratio(h), half_angle=h)
    assert lim.fan_angle == pytest.approx(np.pi / 3, abs=1e-9)
    assert lim.pressure == pytest.approx(2 * K * (1 + np.pi / 3), abs=1e-6)
    # the corner E lies on the 60 deg symmetry axis
    assert np.degrees(np.arctan2(*lim.corner[::-1])) == pytest.approx(60.0, abs=1e-6)


def test_interaction_softens_from_prandtl():
    # the transition to Prandtl comes earlier in a/b than on the square array (the
    # neighbour is closer), and f(a/b) falls monotonically to the limit
    h = hx.HALF_ANGLE
    rt = sl.transition_ratio(half_angle=h)
    assert sl.interaction_pressure(rt, half_angle=h) == pytest.approx(sl.prandtl_pressure(), abs=1e-8)
    assert rt < sl.transition_ratio()
    r = np.linspace(rt, sl.interaction_limit_ratio(h), 6)
    p = [hx.contact_pressure(x) for x in r]
    assert np.all(np.diff(p) < 0)
    with pytest.raises(ValueError, match="half_angle"):
        sl.interaction_field(0.2, half_angle=1.0)


def test_stage2_triangular_pore_edge():
    # the pore face meets the flat at a material angle of 150 deg, so the fan turns pi/3
    # and the pressure next to the pore is 2k(1 + pi/3), the Stage I limit pressure (as
    # 2k(1 + pi/4) on the square array); the field fits for a >= s = b - sqrt(3) a, i.e.
    # a/b >= 1/(1 + sqrt 3)
    assert np.degrees(hx.stage2_material_angle(0.45)) == pytest.approx(150.0, abs=1e-9)
    assert hx.stage2_edge_pressure(0.45) == pytest.approx(2 * K * (1 + np.pi / 3), rel=1e-12)
    assert hx.stage2_validity_ratio() == pytest.approx(1 / (1 + np.sqrt(3)), abs=1e-12)
    assert hx.relative_density_stage2(hx.FULL_CONTACT) == pytest.approx(1.0, abs=1e-15)
    assert np.isnan(hx.contact_pressure(0.3))  # beyond the Stage I limit
    with pytest.raises(ValueError, match="below the hexagonal Stage II"):
        hx.stage2_edge_pressure(0.3)


def test_mean_stress_equals_minus_p_when_dense():
    # Love's formula: flats covering the whole cell side carry the hydrostatic stress
    assert hx.macroscopic_mean_stress(hx.FULL_CONTACT, 2.0) == pytest.approx(-2.0, rel=1e-12)
    assert sl.macroscopic_mean_stress(1.0, 2.0) == pytest.approx(-2.0, rel=1e-12)


def test_hexagonal_and_square_curves_of_fig5b():
    # Sec. 3.3: -Sigma_m against (D - D0)/(1 - D0) is "almost independent of the particle
    # arrangement".  With the same constructions on both arrays the hexagonal Stage I
    # curve lies 6-22 % above the square one (docs/analytical.md); the test asserts the
    # measured band [1.0, 1.3]: same ordering and within 30 %, which is what "almost
    # independent" can mean on the paper's scale (0 to 2.4 sigma_Y).
    x, s = hx.mean_stress_curve(num=60)
    ra, ri, pi_, _, _ = figs.pressure_curves()
    r1 = np.concatenate([ra, ri])
    p1 = np.concatenate([np.full_like(ra, sl.prandtl_pressure()), pi_])
    xs = figs.normalised_density(geo.relative_density_hydrostatic_stage1(r1))
    m = (x >= 0.01) & (x <= xs.max())
    assert m.sum() >= 20
    ratio = s[m] / np.interp(x[m], xs, r1 * p1)
    assert 1.0 <= ratio.min() and ratio.max() <= 1.3
    assert np.all(np.diff(s) > 0)
