"""How distorted the cells have become: the mesh motion's deformation gradient per cell.

The updated-Lagrangian mesh moves with the material, so after large strains the cells are
what the plastic flow made of them. At points of every cell (its vertices, edge midpoints
and quadrature points: a curved P2 cell folds at a vertex first) the motion since the start
is F = J J0^-1, with J the current and J0 the initial Jacobian of the cell's map. Plastic flow
is isochoric, so det F stays near 1 while the cells shear; the measure of distortion is the
stretch ratio s_max / s_min of F (its singular values), and det F <= 0 means a folded cell.

``MeshQuality.measure()`` gives both over the whole mesh (collective). The driver records
them with every increment and stops with a clear error (``check_distortion``) when a cell
folds or stretches past ``solver.max_element_stretch``, before the answers go wrong
silently. The same on every cell: triangles and tetrahedra.
"""

from __future__ import annotations

import numpy as np
import ufl

from compaction.compat import MPI, dolfinx


def _reference_points(mesh) -> np.ndarray:
    """Vertices, edge midpoints and the centroid of the reference cell."""
    tdim = mesh.topology.dim
    vertices = np.vstack([np.zeros(tdim), np.eye(tdim)])
    edges = [0.5 * (vertices[i] + vertices[j]) for i in range(tdim + 1) for j in range(i + 1, tdim + 1)]
    return np.vstack([vertices, edges, vertices.mean(axis=0)])


def determinant_and_stretch(F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """det F and s_max / s_min of a stack of 2x2 or 3x3 matrices F (shape (n, d, d)).

    In 2D in closed form: with a = |F|^2 (Frobenius) and d = det F the squared singular
    values are (a +- sqrt(a^2 - 4 d^2)) / 2, so s_max / s_min = s_max^2 / |d|. Why: numpy's
    stacked SVD and determinant call LAPACK once per matrix, and the probes measure 23k
    of them after every increment (10 % of a yield surface's time, 15 ms per increment on
    the quarter cell); the closed form takes a few numpy passes. In 3D the SVD (3D runs
    are dominated by the factorisation)."""
    if F.shape[-1] == 2:
        det = F[:, 0, 0] * F[:, 1, 1] - F[:, 0, 1] * F[:, 1, 0]
        a = np.einsum("nij,nij->n", F, F)
        s_max2 = 0.5 * (a + np.sqrt(np.maximum(a * a - 4.0 * det * det, 0.0)))
        return det, s_max2 / np.maximum(np.abs(det), 1e-300)
    s = np.linalg.svd(F, compute_uv=False)
    return np.linalg.det(F), s[:, 0] / np.maximum(s[:, -1], 1e-300)


class MeshQuality:
    """det F and the stretch ratio of the mesh motion since construction (see module docstring)."""

    def __init__(self, mesh):
        self.mesh = mesh
        self.points = _reference_points(mesh)
        self._jacobian = dolfinx.fem.Expression(ufl.Jacobian(mesh), self.points)
        self.cells = np.arange(mesh.topology.index_map(mesh.topology.dim).size_local, dtype=np.int32)
        self._J0_inv = np.linalg.inv(self._evaluate())

    def _evaluate(self) -> np.ndarray:
        gdim = self.mesh.geometry.dim
        return self._jacobian.eval(self.mesh, self.cells).reshape(-1, gdim, gdim)

    def measure(self) -> tuple[float, float]:
        """(smallest det F, largest stretch ratio) over all cells and points."""
        F = self._evaluate() @ self._J0_inv
        det, stretch = determinant_and_stretch(F) if len(F) else (np.array([np.inf]), np.ones(1))
        comm = self.mesh.comm
        return (comm.allreduce(float(det.min()), op=MPI.MIN), comm.allreduce(float(stretch.max()), op=MPI.MAX))

    def worst_cell_position(self) -> np.ndarray:
        """Centroid (rank-local search, gathered) of the most stretched cell."""
        F = self._evaluate() @ self._J0_inv
        worst = determinant_and_stretch(F)[1].reshape(len(self.cells), len(self.points)).max(axis=1)
        i = int(np.argmax(worst)) if len(worst) else -1
        local = (float(worst[i]) if i >= 0 else -1.0,
                 self.mesh.geometry.x[dolfinx.mesh.entities_to_geometry(self.mesh, self.mesh.topology.dim,
                                                                       np.array([i], np.int32))[0]].mean(axis=0)
                 if i >= 0 else None)
        return max(self.mesh.comm.allgather(local), key=lambda v: v[0])[1]


#: det F at or below which a cell counts as folded
FOLDED_JACOBIAN = 0.05


def check_state(quality: MeshQuality, row: dict, scene, increment: int, t: float) -> None:
    """What every cell checks after each increment, once its history row is written: the
    mesh (``check_distortion``) and the contact overlap (``check_penetration``)."""
    check_distortion(quality, row, scene.solver.max_element_stretch, increment, t)
    check_penetration(row, scene.contact.max_penetration, scene.mesh.radius, scene.contact.gamma0, increment, t)


def check_penetration(row: dict, limit: float, radius: float, gamma0: float, increment: int, t: float) -> None:
    """Raise ``ContactOverlap`` once ``row``'s ``max_penetration`` passes ``limit`` R0: the
    penalty's overlap p h / (gamma0 E) grows with the contact pressure, and a stiff
    response (N = 1: pressures of hundreds of sigma_Y) would otherwise be measured with
    the plates inside the cell. Every rank sees the same row, so all raise together."""
    from compaction.solver.stepping import ContactOverlap

    if row["max_penetration"] <= limit * radius:
        return
    raise ContactOverlap(
        f"contact penetration too large after increment {increment} (D = {row['D']:.5f}): a surface node "
        f"overlaps a plate by {row['max_penetration'] / radius:.2e} R0 > contact.max_penetration = {limit:g} "
        f"(the contact pressure is {max(row.get('p1', 0.0), row.get('p2', 0.0)):.3g} sigma_Y); what to try: "
        f"a stiffer penalty (contact.gamma0, now {gamma0:g}; the overlap falls as 1 / gamma0), Nitsche contact "
        f"(contact.variant), or a finer mesh at the contacts (mesh.contact_ratio)", increment, t)


def check_distortion(quality: MeshQuality, row: dict, limit: float, increment: int, t: float) -> None:
    """Raise ``MeshDistortion`` (a ``SolveFailure``: the run stops with its history) once
    ``row``'s ``min_jacobian`` / ``max_stretch`` (from ``quality.measure()``) show a folded
    cell or one stretched past ``limit``. Collective when it raises."""
    from compaction.solver.stepping import MeshDistortion

    if row["min_jacobian"] > FOLDED_JACOBIAN and row["max_stretch"] <= limit:
        return
    where = quality.worst_cell_position()
    what = (f"a cell folded (det F = {row['min_jacobian']:.3g})" if row["min_jacobian"] <= FOLDED_JACOBIAN else
            f"a cell is stretched {row['max_stretch']:.1f}:1 (solver.max_element_stretch = {limit:g})")
    names = ("x", "y", "z")[: len(where)] if quality.mesh.geometry.dim == 3 else ("x", "y")
    position = f"({', '.join(names)}) = ({', '.join(f'{where[i]:.3f}' for i in range(len(names)))})"
    raise MeshDistortion(
        f"mesh too distorted after increment {increment} (D = {row['D']:.5f}): {what} near "
        f"{position}; the cell cannot be compacted further on this mesh; what to try: "
        f"stop at a lower path.target_density, or refine there (mesh.size, mesh.contact_ratio)", increment, t)
