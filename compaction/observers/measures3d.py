"""What is measured on the 3D cell of the cubic array of spheres after each converged
increment: Eqs. 2-6 generalised to three plates.

Conventions (the octant's, on both cells):

- ``A_i``: the area of deformed particle surface under positive contact pressure on plate i
  within the octant, a quarter of the contact disc (the 1/48 wedge sees one eighth of the
  disc of plate 1 only, and its A_1 is doubled; on the hydrostatic path A_2 = A_3 = A_1);
- ``a_i = sqrt(4 A_i / pi)``: the radius of the whole contact disc of that area, the 3D
  counterpart of the contact half-width a_i of the fibres;
- ``a_i_nodes``: the contact radius read off the deformed surface nodes, as the 2D
  ``a1_nodes`` (``contact_radius``), and ``p_i_nodes = F_i / (pi a_i_nodes^2 / 4)``. On
  coarse tetrahedra it is the better estimate of the contact pressure. The facet-quadrature
  area A_i counts only the points under positive pressure; on coarse contact elements it
  falls short of the touching surface, the more so the stiffer the penalty: on the wedge's
  0.0225 R0 contact elements at yield strain 1e-3, gamma0 10 instead of 1 moves Sigma_m at
  D = 0.56 by 1.7 % but p_i from 2.99 to 3.58 sigma_Y. At the paper's yield strain 1e-4
  (gamma ~ E / h ten times stiffer) and a / R0 = 0.05-0.15: p_i 3.81 / 3.45 / 3.16 and
  p_i_nodes 3.21 / 3.00 / 2.94 sigma_Y on contact elements 0.0225 / 0.015 / 0.0105 R0, both
  falling towards Ishlinsky's 2.84, the node estimate faster (both measurements:
  benchmarks/results/sphere_contact_pressure.md);
- ``F_i``: the force on plate i within the octant (a quarter of the contact's force; the
  wedge's doubled), and ``p_i = F_i / A_i`` the mean contact pressure;
- ``Sigma_i = -F_i / (b_j b_k)``: the macroscopic stress, the force 4 F_i on the cell face
  2 b_j x 2 b_k (Eqs. 5-6 in 3D; the average-stress theorem, see ``bulk_plate_forces``),
  and ``Sigma_m = (Sigma_1 + Sigma_2 + Sigma_3) / 3``;
- ``Sigma_m_volume``: tr(sigma) / 3 averaged over the cell (virtual work with v = x), the
  equilibrium check of Sigma_m, as in 2D;
- ``D`` from the strains (Eq. 4 in 3D, ``cells.paths``) and ``D_volume`` from the deformed
  volume: V / (b1 b2 b3) on the octant, V / (b^3 / 6) on the wedge x >= y >= z;
- ``max_penetration``: the largest overlap of a surface node with a plate.
"""

from __future__ import annotations

import math

import numpy as np
import ufl

from compaction.compat import MPI, dolfinx
from compaction.model.material import as_tensor3
from compaction.observers.measures import SurfaceNodes

COLUMNS_3D = (
    ("increment", "converged increment number"),
    ("lam", "path parameter t: E = t d, |d| = 1 (length of the path in strain space)"),
    ("E1", "macroscopic log strain ln(b1 / R0), Eq. 2"),
    ("E2", "macroscopic log strain ln(b2 / R0), Eq. 3"),
    ("E3", "macroscopic log strain ln(b3 / R0)"),
    ("b1", "plate position along x1 (half spacing), R0 exp(E1)"),
    ("b2", "plate position along x2"),
    ("b3", "plate position along x3"),
    ("D", "relative density from the strains, (pi/6) exp(-(E1 + E2 + E3)) (Eq. 4 in 3D)"),
    ("D_volume", "relative density from the deformed particle volume"),
    ("A1", "contact area on plate 1 within the octant (a quarter of the contact disc)"),
    ("A2", "contact area on plate 2 within the octant"),
    ("A3", "contact area on plate 3 within the octant"),
    ("a1", "equivalent contact radius sqrt(4 A1 / pi)"),
    ("a2", "equivalent contact radius sqrt(4 A2 / pi)"),
    ("a3", "equivalent contact radius sqrt(4 A3 / pi)"),
    ("a1_nodes", "contact radius on plate 1 read off the surface nodes (contact_radius)"),
    ("a2_nodes", "contact radius on plate 2 read off the surface nodes"),
    ("a3_nodes", "contact radius on plate 3 read off the surface nodes"),
    ("F1", "force on plate 1 within the octant (integral of the contact pressure)"),
    ("F2", "force on plate 2 within the octant"),
    ("F3", "force on plate 3 within the octant"),
    ("p1", "mean contact pressure F1 / A1"),
    ("p2", "mean contact pressure F2 / A2"),
    ("p3", "mean contact pressure F3 / A3"),
    ("p1_nodes", "mean contact pressure F1 / (pi a1_nodes^2 / 4)"),
    ("p2_nodes", "mean contact pressure F2 / (pi a2_nodes^2 / 4)"),
    ("p3_nodes", "mean contact pressure F3 / (pi a3_nodes^2 / 4)"),
    ("Sigma1", "macroscopic stress -F1 / (b2 b3)"),
    ("Sigma2", "macroscopic stress -F2 / (b3 b1)"),
    ("Sigma3", "macroscopic stress -F3 / (b1 b2)"),
    ("Sigma_m", "mean macroscopic stress (Sigma1 + Sigma2 + Sigma3) / 3"),
    ("Sigma_m_volume", "Sigma_m as the cell average of the Cauchy stress, tr(sigma) / 3 over the cell "
                       "(equilibrium check of Sigma_m)"),
    ("max_penetration", "largest overlap of a surface node with a plate"),
    ("min_jacobian", "smallest det F of the mesh motion over the cells (1: no volume change; <= 0: folded)"),
    ("max_stretch", "largest stretch ratio (singular values of the mesh motion) of a cell"),
    ("newton_iterations", "SNES iterations of the increment (the attempt that converged)"),
    ("linear_iterations", "Krylov iterations of the increment (1 per Newton iteration with LU)"),
    ("failed_iterations", "SNES iterations spent in the attempts that were cut back"),
    ("cutbacks", "failed attempts before the increment converged"),
    ("wall_time", "seconds spent on the increment"),
)

#: the wedge x >= y >= z is 1/6 of the octant; it holds half of plate 1's quarter disc
WEDGE_SHARE = 2.0


class SurfaceNodes3(SurfaceNodes):
    """``SurfaceNodes`` with all three coordinates."""

    def coordinates(self) -> np.ndarray:
        return self._order.gather(self.mesh.geometry.x[self.nodes, :3])


def contact_radius(r: np.ndarray, gap: np.ndarray, tolerance: float) -> float:
    """Radius of the contact disc centred on r = 0, from surface nodes at distance ``r`` from
    the plate's axis with gaps ``gap``: the 3D counterpart of ``measures.contact_half_width``.

    The nodes with gap <= ``tolerance`` touch. The edge lies beyond the outermost touching
    node r_c; the free surface leaves the plate tangentially, its gap growing as the square of
    the distance from the edge, so the edge is where the line through sqrt(gap) of the two
    nearest open nodes beyond r_c reaches zero, clipped to [r_c, first open node]. Nodes of
    every azimuth are pooled (the contact is nearly circular), hence r_c and not the first
    open node in r. Returns 0 if no node within ``tolerance`` of the axis's node touches."""
    r, gap = np.asarray(r), np.asarray(gap)
    touching = gap <= tolerance
    if not touching.any() or not touching[np.argmin(r)]:
        return 0.0
    rc = float(r[touching].max())
    beyond = np.flatnonzero(~touching & (r > rc))
    if len(beyond) < 2:
        return rc
    beyond = beyond[np.argsort(r[beyond])][:2]
    (t1, t2), (s1, s2) = r[beyond], np.sqrt(np.maximum(gap[beyond], 0.0))
    if s2 <= s1 or t2 <= t1:
        return rc
    edge = t1 - (t2 - t1) * s1 / (s2 - s1)
    return float(np.clip(edge, rc, t1))


def sphere_measures(path, t: float, problem, surface: SurfaceNodes3, wedge: bool,
                    gap_tolerance: float = 1e-5) -> dict:
    """The measures of the module docstring on the converged, moved mesh at ``t`` on
    ``path`` (a ``cells.paths.StrainPath3``); ``gap_tolerance`` (length) decides which nodes
    touch for ``a*_nodes``."""
    E = path.strains(t)
    b = path.plate_positions(t)
    forces = problem.plate_forces()
    areas = problem.contact_lengths()  # in 3D the measure of the facets: an area
    if wedge:  # plate 1 only; by symmetry the three contacts are the same
        forces = [WEDGE_SHARE * forces[0]] * 3
        areas = [WEDGE_SHARE * areas[0]] * 3
    x = surface.coordinates()
    plates = (0,) if wedge else (0, 1, 2)
    penetration = max(0.0, max(float(np.max(x[:, i] - b[i])) for i in plates))
    volume = problem.area()  # the measure of the cells: a volume
    cell_volume = b[0] ** 3 / 6.0 if wedge else b[0] * b[1] * b[2]
    row = dict(lam=t, E1=E[0], E2=E[1], E3=E[2], b1=b[0], b2=b[1], b3=b[2], D=path.density(t),
               D_volume=volume / cell_volume, max_penetration=penetration)
    faces = (b[1] * b[2], b[2] * b[0], b[0] * b[1])
    radii = []
    for i in plates:
        others = [j for j in range(3) if j != i]
        radii.append(contact_radius(np.hypot(x[:, others[0]], x[:, others[1]]), b[i] - x[:, i], gap_tolerance))
    if wedge:
        radii = radii * 3
    for i in range(3):
        row[f"a{i + 1}_nodes"] = radii[i]
        A_nodes = math.pi * radii[i] ** 2 / 4.0  # the octant's quarter disc
        row[f"p{i + 1}_nodes"] = forces[i] / A_nodes if A_nodes > 0 else 0.0
        A, F = areas[i], forces[i]
        row[f"A{i + 1}"] = A
        row[f"a{i + 1}"] = math.sqrt(4.0 * A / math.pi)
        row[f"F{i + 1}"] = F
        row[f"p{i + 1}"] = F / A if A > 0 else 0.0
        row[f"Sigma{i + 1}"] = -F / faces[i]
    row["Sigma_m"] = (row["Sigma1"] + row["Sigma2"] + row["Sigma3"]) / 3.0
    # virtual work with v = x (admissible on both cells: every symmetry plane passes through
    # the centre): the integral of tr(sigma) over the solid is -sum F_i b_i over the piece's
    # plates, so its average over the piece is Sigma_m (up to penetration and Newton residual)
    row["Sigma_m_volume"] = sum(problem.normal_stress_integrals()[:3]) / (3.0 * cell_volume)
    return row


class BulkPlateForces:
    """The plate forces from the stresses inside the particle (the average-stress theorem),
    a check on the contact tractions independent of the contact terms.

    Virtual work with v = (x_i / b_i) e_i, admissible on the octant (zero on x_i = 0,
    tangential on the other symmetry planes and frictionless plates), gives
    int sigma_ii dV = -int p x_i dA ~ -b_i F_i, so F_i = -(1 / b_i) int sigma_ii dV to the
    Newton tolerance and the penetration (x_i = b_i on the contact). On the wedge the
    sliding planes forbid that v; v = x / b is admissible there (tangential on every plane
    through the centre), and plate 1 alone does work: F_1 = -(1 / b) int tr(sigma) dV.
    Forces are the octant's (the wedge's doubled), as in ``sphere_measures``.
    """

    def __init__(self, problem, wedge: bool):
        self.problem, self.wedge = problem, wedge
        S = as_tensor3(problem.state.sigma)
        dx = problem.collocation.measure
        exprs = [ufl.tr(S)] if wedge else [S[i, i] for i in range(3)]
        self._forms = [dolfinx.fem.form(e * dx) for e in exprs]

    def forces(self, b) -> list[float]:
        comm = self.problem.mesh.comm
        ints = [comm.allreduce(dolfinx.fem.assemble_scalar(f), op=MPI.SUM) for f in self._forms]
        if self.wedge:
            return [-WEDGE_SHARE * ints[0] / b[0]]
        return [-ints[i] / b[i] for i in range(3)]
