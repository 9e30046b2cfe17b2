"""The geometry of a probed yield surface, in numpy only (the demos draw without dolfinx):
the surface as a polyline, distances to it, the sensitivity to the yield definition,
convexity, and the two measures of a vertex at the loading point (Secs. 4.3, 6)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def surface_polyline(S1, S2) -> np.ndarray:
    """The finite yield points as an (n, 2) array ordered by their polar angle
    theta = atan2(-Sigma2, -Sigma1) in the compressive quadrant: the FE yield surface as
    a polyline from the Sigma1 axis (theta = 0) to the Sigma2 axis (theta = 90 deg)."""
    P = np.column_stack([np.asarray(S1, float), np.asarray(S2, float)])
    P = P[np.all(np.isfinite(P), axis=1)]
    theta = np.arctan2(-P[:, 1], -P[:, 0])
    return P[np.argsort(theta, kind="stable")]


def distance_to_polyline(point, poly: np.ndarray) -> float:
    """Euclidean distance from ``point`` to the polyline ``poly`` (n, 2)."""
    x = np.asarray(point, float)
    if len(poly) == 1:
        return float(np.hypot(*(x - poly[0])))
    a, b = poly[:-1], poly[1:]
    ab = b - a
    w = np.einsum("ij,ij->i", x - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
    q = a + np.clip(w, 0.0, 1.0)[:, None] * ab
    return float(np.min(np.hypot(*(x - q).T)))


def surface_sensitivity(table: dict, scale: float) -> float:
    """How far the yield points for half and for twice the tangent fraction lie from the
    surface of the nominal points (max over probes, divided by ``scale``, e.g. the loading
    stress |Sigma_L|). A point that slides along the surface as the fraction changes
    (a strain probe whose direction is not normal to the surface there) does not count:
    the surface, not each point, is what must not depend on the definition."""
    poly = surface_polyline(table["Sigma1"], table["Sigma2"])
    d = [distance_to_polyline((table[f"Sigma1_{w}"][i], table[f"Sigma2_{w}"][i]), poly)
         for w in ("low", "high") for i in range(len(table["psi"]))
         if np.isfinite(table[f"Sigma1_{w}"][i]) and np.isfinite(table["Sigma1"][i])]
    return max(d) / scale if d else float("nan")


def convexity_defect(S1, S2) -> float:
    """Largest distance by which a yield point lies inside the convex hull of all the
    points and the origin (0 for a convex surface; Drucker's postulate makes the limit
    surface of the stable elastic-plastic cell convex)."""
    from scipy.spatial import ConvexHull

    P = surface_polyline(S1, S2)
    pts = np.vstack([P, [[0.0, 0.0]]])
    hull = ConvexHull(pts)
    # facets: n . x + c <= 0 inside; distance inside = -(n . x + c)
    depth = -(pts[:-1] @ hull.equations[:, :2].T + hull.equations[:, 2])
    return float(max(0.0, depth.min(axis=1).max()))


@dataclass(frozen=True)
class Vertex:
    """Two measures of a vertex of the surface at the loading point Sigma_L (Secs. 4.3, 6).

    ``cone``: the probe angles psi (degrees, contiguous around the loading direction)
    whose limit yield points lie within ``tolerance`` x |Sigma_L| of Sigma_L, i.e. a lower
    bound on the normal cone there: on a smooth surface one strain direction alone is
    normal at a point, so the cone has zero width; at a vertex it has a finite one.
    ``angle``: the interior angle (degrees) at Sigma_L between the chords to the nearest
    yield points on either side (in polar angle) that are at least ``min_distance`` x
    |Sigma_L| from it: near 180 deg on a smooth surface, well below it at a corner."""

    cone: tuple[float, float] | None
    angle: float
    tolerance: float
    min_distance: float

    @property
    def cone_width(self) -> float:
        return self.cone[1] - self.cone[0] if self.cone else 0.0


def vertex_at(loading, psi, S1, S2, tolerance: float = 0.01, min_distance: float = 0.05) -> Vertex:
    SL = np.asarray(loading, float)
    scale = float(np.hypot(*SL))
    psi, S1, S2 = (np.asarray(x, float) for x in (psi, S1, S2))
    ok = np.isfinite(S1) & np.isfinite(S2)
    psi, S1, S2 = psi[ok], S1[ok], S2[ok]
    order = np.argsort(psi)
    psi, S1, S2 = psi[order], S1[order], S2[order]
    dist = np.hypot(S1 - SL[0], S2 - SL[1]) / scale
    cone = None
    if len(psi):
        i0 = int(np.argmin(dist))
        if dist[i0] <= tolerance:
            lo = hi = i0
            while lo > 0 and dist[lo - 1] <= tolerance:
                lo -= 1
            while hi < len(psi) - 1 and dist[hi + 1] <= tolerance:
                hi += 1
            cone = (float(psi[lo]), float(psi[hi]))
    theta_L = math.atan2(-SL[1], -SL[0])
    theta = np.arctan2(-S2, -S1)
    far = dist >= min_distance
    angle = float("nan")
    sides = []
    for side in (theta < theta_L, theta > theta_L):
        idx = np.flatnonzero(side & far)
        if len(idx) == 0:
            break
        j = idx[np.argmin(np.abs(theta[idx] - theta_L))]
        sides.append(np.array([S1[j], S2[j]]) - SL)
    if len(sides) == 2:
        u, v = sides
        angle = math.degrees(math.acos(np.clip(u @ v / (np.hypot(*u) * np.hypot(*v)), -1.0, 1.0)))
    return Vertex(cone, angle, tolerance, min_distance)


def radius_ratio(S1, S2, other_S1, other_S2) -> np.ndarray:
    """|Sigma| of each point (S1, S2) over the radius of the surface (other_S1, other_S2)
    along the same ray from the origin: below 1 inside that surface, above 1 outside. The
    other surface must be star-shaped about the origin in the compressive quadrant (the
    slip-line and Gurson surfaces are), and is interpolated linearly in the polar angle."""
    S1, S2, o1, o2 = (np.asarray(x, float) for x in (S1, S2, other_S1, other_S2))
    angle = np.arctan2(-o2, -o1)
    order = np.argsort(angle)
    ray = np.interp(np.arctan2(-S2, -S1), angle[order], np.hypot(o1, o2)[order])
    return np.hypot(S1, S2) / ray
