"""The unit cell of the simple-cubic array of spheres (issue 11): the 3D case the paper's
square array of cylinders is "a prototype for" (Sec. 1).

A sphere of radius R0 at the centre of a cube of side 2 b_i, pressed by six rigid, flat,
frictionless plates x_i = +-b_i, b_i = R0 exp(E_i) (Eqs. 2-3 in 3D), along a proportional
path E = t d (``cells.paths.StrainPath3``). By the cube's symmetries two pieces suffice:

- the octant x, y, z >= 0 for any path: the faces x_i = 0 on rollers (u_i = 0), the plates
  at x_i = b_i (``Plate`` with a 3D normal);
- the 1/48 wedge x >= y >= z >= 0 on the hydrostatic path (d1 = d2 = d3), as the eighth
  cell is used in 2D: z = 0 on rollers, the planes x = y and y = z sliding planes (the 2D
  eighth cell's y = x line, ``SlidingLine`` with a 3D normal), one plate at x = b, whose
  contact the wedge holds an eighth of; the other two contacts are its images.

The model pieces are the 2D cell's, unchanged (``IncrementalProblem``: J2 with the six
stress components, Nanson's formula for the surface stretch, history collocated at the
4-point rule of P2 tetrahedra in DG1); the measures are ``observers.measures3d``.
"""

from __future__ import annotations

import math

from compaction.cells.meshing import CellMesh, mesh_from_geo
from compaction.cells.paths import StrainPath3, path_direction_3d
from compaction.compat import MPI
from compaction.model.increment import (
    Dirichlet,
    Discretisation,
    IncrementalProblem,
    Plate,
    SlidingLine,
)
from compaction.model.material import J2Material
from compaction.observers.measures3d import COLUMNS_3D, SurfaceNodes3, sphere_measures
from compaction.observers.quality import MeshQuality, check_state
from compaction.scene import NITSCHE_VARIANTS, Scene, newton_factorisation_reuse, newton_tangent_hardening, validate
from compaction.solver import linear

# Physical surface tags of sphere_cell.geo
SYMMETRY_X, SYMMETRY_Y, SURFACE, SYMMETRY_XY, SYMMETRY_Z, SYMMETRY_YZ = 1, 2, 3, 4, 5, 6


def uses_wedge(scene: Scene) -> bool:
    """The 1/48 wedge for mesh.cell = "wedge", or "auto" on the hydrostatic path."""
    if scene.mesh.cell == "auto":
        d = path_direction_3d(scene)
        return max(d) - min(d) < 1e-12
    return scene.mesh.cell == "wedge"


def sphere_cell_mesh(radius: float = 1.0, size: float = 0.2, contact_ratio: float = 0.25, wedge: bool = False,
                     order: int = 2, comm=MPI.COMM_WORLD) -> CellMesh:
    """Mesh the octant (or the 1/48 wedge) of the sphere (``meshes/sphere_cell.geo``)."""
    params = {"R0": radius, "h": size, "ratio": contact_ratio, "octant": 0.0 if wedge else 1.0}
    mesh, tags = mesh_from_geo("sphere_cell.geo", params, 3, order, comm)
    return CellMesh(mesh, tags, radius, "wedge" if wedge else "octant")


def discretisation(scene: Scene) -> Discretisation:
    """The scene's discretisation, as ``simulation.UnitCell`` makes it."""
    c, s = scene.contact, scene.solver
    theta = NITSCHE_VARIANTS[c.variant]
    return Discretisation(
        order=scene.mesh.order,
        quadrature_degree=s.quadrature_degree or None,
        facet_degree=c.facet_degree,
        gamma0=c.gamma0,
        contact="penalty" if theta is None else "nitsche",
        theta=1.0 if theta is None else theta,
    )


def increment_solver(scene: Scene, problem, force_scale: float):
    """(IncrementSolver, linear-solver kind) with the scene's Newton and linear settings."""
    s = scene.solver
    V = problem.V
    dofs = V.dofmap.index_map.size_global * V.dofmap.index_map_bs
    kind = linear.choose(s.linear_solver, problem.gdim, dofs)
    options = {"snes_linesearch_type": s.linesearch, "snes_max_it": s.max_iterations,
               "snes_atol": s.force_tolerance * force_scale, **s.petsc}
    return linear.increment_solver(problem, kind, options, newton_tangent_hardening(scene),
                                   newton_factorisation_reuse(scene)), kind


class SphereCell:
    """The octant or wedge of a sphere of the cubic array: mesh, problem, solver, measures."""

    columns = COLUMNS_3D

    def __init__(self, scene: Scene, comm=MPI.COMM_WORLD):
        self.scene = scene = validate(scene)
        if scene.array.kind != "cubic-spheres":
            raise ValueError(f"SphereCell needs array.kind = 'cubic-spheres', not {scene.array.kind!r}")
        self.wedge = uses_wedge(scene)
        self.cell_name = "wedge" if self.wedge else "octant"
        m = scene.material
        self.material = J2Material.from_yield_strain(m.sigma_Y, m.yield_strain, m.nu, m.N)
        self.R0 = R0 = scene.mesh.radius
        self.cell = sphere_cell_mesh(R0, scene.mesh.size, scene.mesh.contact_ratio, self.wedge, scene.mesh.order, comm)
        if self.wedge:
            plates = [Plate((1.0, 0.0, 0.0), SURFACE, R0, "x1")]
            dirichlet = [Dirichlet(2, tag=SYMMETRY_Z)]
            r2 = math.sqrt(0.5)
            lines = [SlidingLine((-r2, r2, 0.0), SYMMETRY_XY), SlidingLine((0.0, r2, -r2), SYMMETRY_YZ)]
        else:
            plates = [Plate(e, SURFACE, R0, f"x{i + 1}")
                      for i, e in enumerate(((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)))]
            dirichlet = [Dirichlet(0, tag=SYMMETRY_X), Dirichlet(1, tag=SYMMETRY_Y), Dirichlet(2, tag=SYMMETRY_Z)]
            lines = []
        self.problem = IncrementalProblem(self.cell.mesh, self.material, discretisation(scene), self.cell.facet_tags,
                                          plates, lines, dirichlet)
        # the residual is a nodal force: sigma_Y R0^2 in 3D
        self.solver, self.linear_solver = increment_solver(scene, self.problem, m.sigma_Y * R0**2)
        self.surface = SurfaceNodes3(self.cell.mesh, self.cell.facet_tags, SURFACE)
        self.quality = MeshQuality(self.cell.mesh)

    def compaction_path(self) -> tuple[StrainPath3, float]:
        path = StrainPath3.proportional(path_direction_3d(self.scene), self.R0)
        return path, path.t_for_density(self.scene.path.target_density)

    def move_plates(self, path: StrainPath3, t: float) -> None:
        b = path.plate_positions(t)
        self.problem.set_plate_positions([b[0]] if self.wedge else list(b))

    def measure(self, path: StrainPath3, t: float) -> dict:
        row = sphere_measures(path, t, self.problem, self.surface, self.wedge,
                              self.scene.contact.gap_tolerance * self.R0)
        row["min_jacobian"], row["max_stretch"] = self.quality.measure()
        row["linear_iterations"] = self.solver.snes.getLinearSolveIterations()
        return row

    def check_mesh(self, row: dict, increment: int, t: float) -> None:
        """Stop with the reason once a cell has folded or stretched past the scene's limit, or the
        contact overlaps a plate by more than contact.max_penetration."""
        check_state(self.quality, row, self.scene, increment, t)

    def destroy(self) -> None:
        self.solver.destroy()
