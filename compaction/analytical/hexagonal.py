"""Hexagonal array of cylinders under hydrostatic compaction: the other curve of Fig. 5(b).

Sec. 3.3 compares the square array's -Sigma_m against (D - D0)/(1 - D0) with the slip-line
result for a hexagonal array (D0 = 0.9069, Z = 6, triangular pores in Stage II) taken from
Akisanya and Cocks [15], and concludes that the two are "almost independent of the
particle arrangement".  Ref. [15] is not in our copy, so the hexagonal curve is built here
with exactly the constructions used for the square array (docs/analytical.md, "Hexagonal
array"); only the angle between neighbouring contacts changes, 60 deg instead of 90 deg.

Frame: particle centre O at the origin, contact 2 the flat x2 = b of half-width a, the
neighbouring contact's normal at 30 deg from the x1 axis, so that the symmetry axis between
the two lies at half_angle = 30 deg from the contact normal (45 deg on the square array).
Units: lengths in b, stresses in sigma_Y, k = sigma_Y / sqrt(3).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from .geometry import _check_range
from .slipline import (
    K_SHEAR,
    interaction_limit_ratio,
    interaction_pressure,
    prandtl_pressure,
    transition_ratio,
)

#: Initial relative density of the hexagonal array, pi / (2 sqrt 3) = 0.9069 (Sec. 1).
D0_HEXAGONAL = np.pi / (2.0 * np.sqrt(3.0))

#: Angle between a contact normal and the symmetry axis to the neighbouring contact.
HALF_ANGLE = np.pi / 6.0

#: Contacts per particle.
COORDINATION = 6

#: Largest a/b: the flat covers the whole side of the hexagonal cell (half-width b/sqrt 3).
FULL_CONTACT = 1.0 / np.sqrt(3.0)


def relative_density_stage1(contact_ratio):
    """Hexagonal analogue of Eq. 12: D = [6 a/b + (1 + a^2/b^2)(pi - 6 atan(a/b))] / (2 sqrt 3).

    Same assumption as Sec. 2.2: the material extruded from the six flats spreads over the
    free surface, which stays a circular arc of radius R with a^2 + b^2 = R^2 (Eqs. 7-8).
    The particle is the disc of radius R clipped by six flats at distance b (six triangles
    of area a b plus six arcs of angle pi/3 - 2 atan(a/b)); the cell is the hexagon of
    inscribed radius b, of area 2 sqrt(3) b^2.  At a = 0 this is D0 = pi / (2 sqrt 3).
    """
    r = _check_range("contact_ratio a/b", contact_ratio, 0.0, FULL_CONTACT)
    return (6.0 * r + (1.0 + r * r) * (np.pi - 6.0 * np.arctan(r))) / (2.0 * np.sqrt(3.0))


def pore_side(contact_ratio):
    """Side s / b of the triangular Stage II pore: s = b - sqrt(3) a.

    The pore sits at a vertex V of the hexagonal cell, where three particles meet; its
    vertices are the contact ends, each at distance d = b/sqrt(3) - a from V along a cell
    side, and the sides meet at V at 120 deg, so s = sqrt(3) d.
    """
    r = _check_range("contact_ratio a/b", contact_ratio, 0.0, FULL_CONTACT)
    return 1.0 - np.sqrt(3.0) * r


def relative_density_stage2(contact_ratio):
    """Hexagonal analogue of Eq. 14: D = 1 - (1 - sqrt(3) a/b)^2 / 4.

    Two triangular pores per cell (six vertices, each shared by three cells), each of area
    sqrt(3) s^2 / 4, in a cell of area 2 sqrt(3) b^2.
    """
    return 1.0 - 0.25 * pore_side(contact_ratio) ** 2


def macroscopic_mean_stress(contact_ratio, pressure):
    """Hexagonal analogue of Eq. 15: Sigma_m = -sqrt(3) (a/b) p.

    The average stress of the cell (Love's formula): six contact forces 2 a p at lever b,
    trace(Sigma) = -6 (2 a p) b / (2 sqrt(3) b^2); with the flats covering the whole cell
    side (a/b = 1/sqrt 3) this gives Sigma_m = -p, as it must.  (Eq. 15 follows in the
    same way from four forces on the square cell of area 4 b^2.)
    """
    r = _check_range("contact_ratio a/b", contact_ratio, 0.0, FULL_CONTACT)
    return -np.sqrt(3.0) * r * np.asarray(pressure, float)


def stage2_material_angle(contact_ratio) -> float:
    """Material angle at the contact end P between the contact and the pore face (rad).

    5 pi/6 (150 deg) for every a/b: the pore face runs at 30 deg to the flat, the
    hexagonal counterpart of the square pore's 135 deg.
    """
    _check_range("contact_ratio a/b", contact_ratio, 0.0, FULL_CONTACT)
    # P = V - d e1 and the other end P' = V + d t (t along the next cell side, away from
    # V) for every a/b: only the directions matter, so d = 1
    t = np.array([np.sin(HALF_ANGLE), -np.cos(HALF_ANGLE)])
    face = t + np.array([1.0, 0.0])
    return float(np.pi - np.arctan2(-face[1], face[0]))


def stage2_edge_pressure(contact_ratio) -> float:
    """Contact pressure next to the triangular pore: 2k(1 + pi/3) = 2.364 sigma_Y.

    The outer part of the Fig. 6(c) construction around the triangular pore: a uniform
    triangle on the stress-free pore face (p = k), a centred fan at the contact end
    turning the slip lines from 45 deg to the face to 45 deg to the contact, through
    gamma - pi/2 = pi/3, and a uniform triangle under the contact, on a length s of it;
    valid for a >= s.  The square pore's field carries the plastic zone on to the contact
    centre (``slipline.stage2_field``), which gives its mean pressure; that part is not
    built for the triangular pore, so no hexagonal Stage II mean pressure is offered.
    """
    r = float(_check_range("contact_ratio a/b", contact_ratio, 0.0, FULL_CONTACT))
    r_min = stage2_validity_ratio()
    if r < r_min - 1e-12:
        raise ValueError(f"contact_ratio a/b = {r} is below the hexagonal Stage II range "
                         f"[{r_min:.6f}, {FULL_CONTACT:.6f}]")
    psi = stage2_material_angle(r) - 0.5 * np.pi
    return 2.0 * K_SHEAR * (1.0 + psi)


def stage2_validity_ratio() -> float:
    """Smallest a/b for which the triangular-pore field fits, a >= s (computed)."""
    return brentq(lambda r: r - float(pore_side(r)), 0.0, FULL_CONTACT, xtol=1e-15)


def contact_pressure(contact_ratio) -> float:
    """p / sigma_Y versus a/b on the hexagonal array in Stage I (Prandtl, interaction).

    Prandtl up to the transition, then the Fig. 6(b) interaction field with neighbouring
    contacts 60 deg apart up to its limit a/b = 2 - sqrt(3) = tan 15 deg (fan angle pi/3,
    p = 2k(1 + pi/3)); NaN beyond (no hexagonal Stage II mean pressure, see
    ``stage2_edge_pressure``).
    """
    r = float(_check_range("contact_ratio a/b", contact_ratio, 0.0, FULL_CONTACT))
    if r <= transition_ratio(half_angle=HALF_ANGLE):
        return prandtl_pressure()
    if r <= interaction_limit_ratio(HALF_ANGLE):
        return interaction_pressure(r, half_angle=HALF_ANGLE)
    return float("nan")


def mean_stress_curve(num: int = 40, n: int = 48):
    """Fig. 5(b), hexagonal array, Stage I: (x, -Sigma_m) with x = (D - D0)/(1 - D0)."""
    rl = interaction_limit_ratio(HALF_ANGLE)
    rt = transition_ratio(half_angle=HALF_ANGLE)
    out = []
    for r in np.linspace(1e-3, rl, num):
        p = prandtl_pressure() if r <= rt else interaction_pressure(r, n, HALF_ANGLE)
        D = float(relative_density_stage1(r))
        out.append(((D - D0_HEXAGONAL) / (1 - D0_HEXAGONAL), -float(macroscopic_mean_stress(r, p))))
    x, s = (np.array(c) for c in zip(*out))
    return x, s
