"""Small drivers shared by the FE tests: a homogeneous single-element problem."""

import numpy as np

from compaction.compat import MPI, dolfinx
from compaction.model.increment import Discretisation, IncrementalProblem
from compaction.model.material import J2Material
from compaction.solver.newton import IncrementSolver


def material(N, yield_strain=1e-4, nu=0.3):
    return J2Material.from_yield_strain(1.0, yield_strain, nu, N)


def single_element(mesh, mat, dirichlet):
    problem = IncrementalProblem(mesh, mat, Discretisation(order=1), dirichlet=dirichlet)
    return problem, IncrementSolver(problem)


def solve_increment(problem, solver):
    problem.set_dirichlet_increment(1.0)
    problem.apply_dirichlet()
    result = solver.solve()
    assert result.converged, (result.reason_name, result.residual_norms)
    problem.commit()
    return result


def stress_at_first_point(problem):
    """Stored stress (xx, yy, zz, xy[, yz, xz]) of the first local quadrature point."""
    return problem.collocation.values(problem.state.sigma)[0, 0]


def unit_cube():
    return dolfinx.mesh.create_unit_cube(MPI.COMM_SELF, 1, 1, 1, dolfinx.mesh.CellType.tetrahedron)


def unit_square():
    return dolfinx.mesh.create_unit_square(MPI.COMM_SELF, 1, 1)


def on(axis, value):
    return lambda x: np.isclose(x[axis], value)


def perturbation_off(problem, near, x, scale, seed=0):
    """A random direction d (normal samples times ``scale``, a PETSc vector like ``x``) that
    vanishes on the Dirichlet dofs (dolfinx eliminates their columns) and on every dof of
    the cells ``near`` (a mask from ``kink_cells``), so that x + e d moves no quadrature
    point across a kink of the residual."""
    d = x.duplicate()
    d.array[:] = np.random.default_rng(seed).standard_normal(d.array.size) * scale
    bs = problem.V.dofmap.bs
    dofs = np.asarray(problem.V.dofmap.list)[near].reshape(-1)
    for blocked in [*(bc.dof_indices()[0] for bc in problem.bcs), (bs * dofs[:, None] + np.arange(bs)).reshape(-1)]:
        d.array[blocked[blocked < d.array.size]] = 0.0
    return d


def kink_cells(cell, yield_margin, gap_margin):
    """Cells of a ``simulation.UnitCell`` (local, ghosts included) where a small change of
    the current increment du may switch a kink of the residual: a quadrature point whose
    trial Mises stress is within ``yield_margin`` (relative) of its flow stress at the
    start of the increment (the return's elastic/plastic switch), or a surface facet whose
    current gap to plate 1 changes sign over its nodes or comes within ``gap_margin`` of
    zero (the penalty's <-g>). Returns (mask, counts of what is kept outside the mask)."""
    from compaction.mesh import SURFACE

    p = cell.problem
    coll = p.collocation
    q = coll.evaluate(p._q_trial)[:, :, 0]
    flow = coll.values(p.state.flow_stress)[:, :, 0]
    near_yield = np.any(np.abs(q / flow - 1) < yield_margin, axis=1)
    mesh = p.mesh
    mesh.topology.create_connectivity(1, 2)
    facet_cells = mesh.topology.connectivity(1, 2)
    facets = cell.cell.facet_tags.find(SURFACE)
    nodes = dolfinx.mesh.entities_to_geometry(mesh, 1, facets)
    dof_of_node = np.empty(mesh.geometry.x.shape[0], dtype=np.int64)
    dof_of_node[p._node_of_dof] = np.arange(len(p._node_of_dof))
    x = mesh.geometry.x[:, :2] + p.du.x.array.reshape(-1, 2)[dof_of_node]
    g = float(p.plate_positions[0].value) - x[nodes, 0]
    switching = (np.abs(g).min(axis=1) < gap_margin) | (np.sign(g).min(axis=1) != np.sign(g).max(axis=1))
    near_contact = np.zeros(len(q), dtype=bool)
    for f in facets[switching]:
        near_contact[facet_cells.links(f)] = True
    mask = near_yield | near_contact
    kept = {"plastic_cells": int(np.sum(np.any(q > flow, axis=1) & ~mask)),
            "closed_contact_facets": int(np.sum(~switching & (g.max(axis=1) < 0))),
            "masked_cells": int(mask.sum()), "cells": len(mask)}
    return mask, kept


def elastic_area_change_ratio(h, E, nu, from_density=0.79):
    """(D_area / D - 1) / (Sigma_m / (D K)) over the rows with D >= ``from_density``.

    Plastic flow keeps the solid's area, so D from the deformed area (D_area) differs from
    Eq. 4's D only by the elastic areal strain of the solid, tr(sigma) / (3 K) averaged
    over it (plane strain: eps_zz = 0, so areal = volumetric strain). The solid's average
    in-plane mean stress is Sigma_m / D (the cell average includes the empty pore), and
    tr(sigma) = 2 sigma_in + sigma_zz with sigma_zz = sigma_in where the solid flows
    (s_zz = 0) and 2 nu sigma_in where it is elastic: the ratio lies between
    (2 + 2 nu) / 3 = 0.87 and 1. Below D = 0.79 the stresses are too small to measure it
    against the penalty's overlap with the plates (next line)."""
    K = E / (3 * (1 - 2 * nu))
    w = h["D"] >= from_density
    return (h["D_area"][w] / h["D"][w] - 1) / (h["Sigma_m"][w] / (h["D"][w] * K))


#: Bounds for ``elastic_area_change_ratio``: 0.87-1 from the stress state; the material
#: the penalty lets overlap the plate (penetration <= 3e-5 R0 over the contact) adds area,
#: up to 5 % of the elastic change at D = 0.79-0.80 (2e-5 R0 x 0.1 R0 against a change of
#: 6e-5 of the 0.39 R0^2 of solid), which lowers the ratio; 1 % above 1 for round-off.
ELASTIC_AREA_RATIO_BOUNDS = (0.82, 1.01)


#: The default scene carried into Stage II (Sec. 3.2's "increases ... in Stage II"): the
#: one run that test_validation_hydrostatic, _mesh and _paths share (``compacted(**...)``);
#: up to D = 0.95 its history is that of the default scene's own run (same increments).
DEFAULT_TO_098 = {"path": {"target_density": 0.98}}


def residual(cell, x=None):
    """The residual of ``cell`` as SNES sees it (a new PETSc vector), at the iterate ``x``
    (SNES's layout of du; du = 0 when None: the start of an increment)."""
    return cell.solver.residual(x)
