"""The incremental boundary-value problem: one load increment on the current configuration.

Pieces, each from its own module: ``kinematics`` (mid-point strain, Hughes-Winget
rotation), ``material`` (J2 return, Eq. 32), ``contact`` (Nitsche plates), ``history``
(collocated quadrature storage). This module writes the residual

    F(du; v) = int_{Omega_n} sigma(du) : (grad_n v f^-1) det f dx            (virtual work)
             + sum_plates int_{Gamma_n} Nitsche terms * surface stretch ds
             + int_{sliding lines} penalty (x . m)(v . m) ds                 (y = x symmetry)

with its exact derivative as the Jacobian, keeps the state (converged stress, plastic
strain, flow stress), and after convergence commits the state and moves the mesh.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import ufl

from compaction.compat import MPI, dolfinx, geometry_degree, geometry_dofmap
from compaction.model import contact
from compaction.model.history import Collocation
from compaction.model.kinematics import relative_deformation_gradient, spatial_gradient
from compaction.model.material import (
    J2Material,
    ReturnState,
    as_stored,
    cauchy_stress,
    stress_size,
)


@dataclass
class Plate:
    """A rigid flat frictionless plate x . normal = position, touching facets ``tag``."""

    normal: tuple[float, float]
    tag: int
    position: float
    name: str = ""


@dataclass
class SlidingLine:
    """A straight symmetry line through the origin with unit normal ``normal``: the material
    slides along it freely (zero shear) and may not cross it; enforced by a penalty."""

    normal: tuple[float, float]
    tag: int


@dataclass
class Dirichlet:
    """Prescribed increment of one displacement component on facets ``tag`` (or on the
    facets selected by ``marker``), ``value`` a float or a callable x -> array."""

    component: int
    tag: int | None = None
    marker: object = None
    value: object = 0.0


@dataclass
class Discretisation:
    order: int = 2
    quadrature_degree: int | None = None  # default: 2 (k - 1), at least 1
    facet_degree: int = 6
    gamma0: float = 10.0  # Nitsche parameter gamma = gamma0 E / h
    theta: float | None = None  # None: penalty; Nitsche with 1 symmetric, -1 skew, 0 plain
    sliding_penalty: float = 1e3  # penalty = sliding_penalty E / h on symmetry lines

    def resolved_quadrature_degree(self) -> int:
        return self.quadrature_degree or max(1, 2 * (self.order - 1))


@dataclass(frozen=True)
class Checkpoint:
    """A copy of everything an ``IncrementalProblem`` carries from one increment to the
    next, on this rank: the mesh node coordinates (ghosts included), every function's
    local array (displacement, increment, stress, plastic strain, flow stress, the frozen
    return-map fields, the Dirichlet data) and the plate positions. In memory only;
    under MPI each rank holds its own local arrays (the distribution does not change)."""

    geometry: np.ndarray
    arrays: dict
    plate_positions: tuple


@dataclass
class State:
    """Coefficients carrying the history of the solid."""

    sigma: object
    plastic_strain: object
    flow_stress: object
    frozen: ReturnState = field(default=None)


class IncrementalProblem:
    """Residual, Jacobian and state of one increment (see module docstring)."""

    def __init__(
        self,
        mesh,
        material: J2Material,
        disc: Discretisation = Discretisation(),
        facet_tags=None,
        plates: list[Plate] = (),
        sliding_lines: list[SlidingLine] = (),
        dirichlet: list[Dirichlet] = (),
    ):
        if geometry_degree(mesh) != disc.order:
            raise ValueError(
                f"mesh geometry degree {geometry_degree(mesh)} must equal the element "
                f"order {disc.order}: the mesh motion moves the nodes by the displacement dofs"
            )
        self.mesh, self.material, self.disc = mesh, material, disc
        self.facet_tags = facet_tags
        gdim = mesh.geometry.dim
        self.gdim = gdim
        self.V = dolfinx.fem.functionspace(mesh, ("Lagrange", disc.order, (gdim,)))
        self.du = dolfinx.fem.Function(self.V, name="displacement_increment")
        self.u = dolfinx.fem.Function(self.V, name="displacement")
        self.collocation = coll = Collocation(mesh, disc.resolved_quadrature_degree())

        S, Q = coll.space((stress_size(gdim),)), coll.space()
        law = material.hardening
        frozen = ReturnState(flow_n=dolfinx.fem.Function(Q, name="flow_stress"))
        frozen.flow_n.x.array[:] = law.sigma_Y
        self._needs_frozen = law.yields and law.N > 0.0
        if self._needs_frozen:
            frozen.dp_frozen = dolfinx.fem.Function(Q)
            frozen.flow_frozen = dolfinx.fem.Function(Q)
            frozen.slope_frozen = dolfinx.fem.Function(Q)
        self.state = State(
            sigma=dolfinx.fem.Function(S, name="cauchy_stress"),
            plastic_strain=dolfinx.fem.Function(Q, name="equivalent_plastic_strain"),
            flow_stress=frozen.flow_n,
            frozen=frozen,
        )

        du, v = self.du, ufl.TestFunction(self.V)
        sigma, dp, q_trial = cauchy_stress(du, self.state.sigma, frozen, material)
        self.sigma_expr = sigma
        f = relative_deformation_gradient(du)
        F = ufl.inner(sigma, spatial_gradient(v, du)) * ufl.det(f) * coll.measure

        # contact and symmetry-line terms live on the facets of the current mesh
        self.plates = list(plates)
        self.plate_positions = []
        # Cell size for the Nitsche parameter: a DG0 field of the initial mesh (FFCx has no
        # CellDiameter on curved cells; gamma is a stabilisation scale, so the initial size
        # is what it needs).
        h = dolfinx.fem.Function(dolfinx.fem.functionspace(mesh, ("DG", 0)), name="cell_size")
        h.x.array[:] = mesh.h(mesh.topology.dim, coll.cells)
        self.cell_size = h
        gamma = disc.gamma0 * material.E / h
        x = ufl.SpatialCoordinate(mesh) + du
        n = ufl.FacetNormal(mesh)
        ds = ufl.Measure(
            "ds", domain=mesh, subdomain_data=facet_tags,
            metadata={"quadrature_degree": disc.facet_degree},
        )
        self._pressure_forms, self._width_forms = [], []
        for plate in self.plates:
            e = ufl.as_vector(plate.normal)
            b = dolfinx.fem.Constant(mesh, float(plate.position))
            self.plate_positions.append(b)
            stretch = contact.surface_stretch(du, n)
            g = contact.gap(x, b, e)
            if disc.theta is None:  # penalty: no stress on the facets
                snn = ufl.as_ufl(0.0)
                F += contact.penalty_residual(g, v, e, gamma) * stretch * ds(plate.tag)
            else:
                snn = contact.normal_stress(sigma, e)
                dsnn = ufl.derivative(snn, du, v) if disc.theta != 0.0 else None
                F += contact.nitsche_residual(snn, dsnn, g, v, e, gamma, disc.theta) * stretch * ds(plate.tag)
            p = contact.contact_pressure(snn, g, gamma)
            self._pressure_forms.append(dolfinx.fem.form(p * stretch * ds(plate.tag)))
            # contact length: where the Nitsche pressure is positive, on the current surface
            self._width_forms.append(dolfinx.fem.form(ufl.conditional(ufl.gt(p, 0.0), 1.0, 0.0) * stretch * ds(plate.tag)))
        for line in sliding_lines:
            m = ufl.as_vector(line.normal)
            F += disc.sliding_penalty * material.E / h * ufl.dot(x, m) * ufl.dot(v, m) * ds(line.tag)

        self.F_form = dolfinx.fem.form(F)
        self.J_form = dolfinx.fem.form(ufl.derivative(F, du, ufl.TrialFunction(self.V)))
        self.area_form = dolfinx.fem.form(1.0 * ufl.dx(domain=mesh))

        # expressions evaluated at quadrature points
        self._q_trial = coll.expression(q_trial)
        self._commit = coll.expression(ufl.as_vector([*as_stored(sigma, gdim), dp]))
        self._history_cache = None

        # Dirichlet conditions on the increment
        self.bcs, self._dirichlet = [], list(dirichlet)
        fdim = mesh.topology.dim - 1
        for d in self._dirichlet:
            Vc, _ = self.V.sub(d.component).collapse()
            if d.marker is not None:
                facets = dolfinx.mesh.locate_entities_boundary(mesh, fdim, d.marker)
            else:
                facets = facet_tags.find(d.tag)
            dofs = dolfinx.fem.locate_dofs_topological((self.V.sub(d.component), Vc), fdim, facets)
            g = dolfinx.fem.Function(Vc)
            self.bcs.append(dolfinx.fem.dirichletbc(g, dofs, self.V.sub(d.component)))
            d._function = g
        self.set_dirichlet_increment(0.0)

        # mesh motion: geometry node <- displacement dof, cell by cell
        gdofs = geometry_dofmap(mesh)
        vdofs = self.V.dofmap.list
        self._node_of_dof = np.empty(self.V.dofmap.index_map.size_local + self.V.dofmap.index_map.num_ghosts, dtype=np.int64)
        self._node_of_dof[vdofs.reshape(-1)] = gdofs.reshape(-1)

    # -- load ---------------------------------------------------------------------------
    def set_plate_positions(self, positions) -> None:
        for b, value in zip(self.plate_positions, positions):
            b.value = float(value)

    def set_dirichlet_increment(self, scale: float) -> None:
        """Prescribe ``scale`` times each Dirichlet value as this increment's displacement."""
        for d in self._dirichlet:
            if callable(d.value):
                d._function.interpolate(lambda X, d=d: scale * d.value(X))
            else:
                d._function.x.array[:] = scale * d.value

    def apply_dirichlet(self) -> None:
        """Make the current guess of du satisfy the Dirichlet conditions."""
        for bc in self.bcs:
            bc.set(self.du.x.array)
        self.du.x.scatter_forward()

    # -- called from the nonlinear solver ----------------------------------------------------
    def before_residual(self) -> None:
        """Refresh the frozen return-map solution at the current iterate (N > 0)."""
        if not self._needs_frozen:
            return
        coll, st = self.collocation, self.state
        if self._history_cache is None:
            self._history_cache = (coll.values(st.plastic_strain), coll.values(st.flow_stress))
        p_n, flow_n = self._history_cache
        q = coll.evaluate(self._q_trial)
        dp, flow, H = self.material.hardening.radial_return(q, p_n, flow_n, self.material.mu)
        fz = st.frozen
        coll.assign(fz.dp_frozen, dp)
        coll.assign(fz.flow_frozen, flow)
        coll.assign(fz.slope_frozen, H)

    # -- after convergence ---------------------------------------------------------------
    def commit(self) -> None:
        """Store the converged stress and plastic strain, accumulate u, move the mesh."""
        coll, st = self.collocation, self.state
        self.du.x.scatter_forward()
        if self._needs_frozen:
            self.before_residual()
        vals = coll.evaluate(self._commit)
        nsig = stress_size(self.gdim)
        coll.assign(st.sigma, vals[:, :, :nsig])
        p_new = coll.values(st.plastic_strain) + np.maximum(vals[:, :, nsig:], 0.0)
        if self._needs_frozen:
            flow = np.maximum(coll.values(st.frozen.flow_frozen), coll.values(st.flow_stress))
            coll.assign(st.flow_stress, flow)
        coll.assign(st.plastic_strain, p_new)
        self._history_cache = None
        self.u.x.array[:] += self.du.x.array
        x = self.mesh.geometry.x
        x[self._node_of_dof, : self.gdim] += self.du.x.array.reshape(-1, self.gdim)
        # measurements after commit see the converged state on the moved mesh
        self.du.x.array[:] = 0.0

    # -- checkpoint / restore ------------------------------------------------------------
    def _state_functions(self) -> dict:
        st, fz = self.state, self.state.frozen
        funcs = {"u": self.u, "du": self.du, "sigma": st.sigma, "plastic_strain": st.plastic_strain,
                 "flow_stress": st.flow_stress}
        for name in ("dp_frozen", "flow_frozen", "slope_frozen"):
            if getattr(fz, name) is not None:
                funcs[name] = getattr(fz, name)
        for i, d in enumerate(self._dirichlet):
            funcs[f"dirichlet{i}"] = d._function
        return funcs

    def checkpoint(self) -> Checkpoint:
        """The complete state of the problem (see ``Checkpoint``), copied."""
        return Checkpoint(
            geometry=self.mesh.geometry.x.copy(),
            arrays={k: f.x.array.copy() for k, f in self._state_functions().items()},
            plate_positions=tuple(float(b.value) for b in self.plate_positions),
        )

    def restore(self, cp: Checkpoint) -> None:
        """Put the problem back in the state of ``cp`` (taken from this problem), in place:
        the compiled forms and the solver keep pointing at the same arrays."""
        funcs = self._state_functions()
        if set(funcs) != set(cp.arrays) or cp.geometry.shape != self.mesh.geometry.x.shape:
            raise ValueError("checkpoint does not belong to this problem")
        self.mesh.geometry.x[:] = cp.geometry
        for k, f in funcs.items():
            f.x.array[:] = cp.arrays[k]
        self.set_plate_positions(cp.plate_positions)
        self._history_cache = None

    # -- measurements --------------------------------------------------------------------
    def contact_pressure_field(self):
        """Nodal contact pressure p = gamma <-g> of the penalty law on the surface nodes
        (scalar Lagrange function of the element order, zero off the contact), for output.
        For the Nitsche variants this is only the penalty part of their multiplier."""
        if not hasattr(self, "_pressure_field"):
            Vs = dolfinx.fem.functionspace(self.mesh, ("Lagrange", self.disc.order))
            self._pressure_field = dolfinx.fem.Function(Vs, name="contact_pressure")
            fdim = self.mesh.topology.dim - 1
            tags = sorted({pl.tag for pl in self.plates})
            facets = np.unique(np.concatenate([self.facet_tags.find(t) for t in tags])) if tags else np.empty(0, np.int32)
            f2c = self.mesh.topology.connectivity(fdim, fdim + 1)
            cells = np.unique(np.concatenate([f2c.links(f) for f in facets])) if len(facets) else np.empty(0, np.int32)
            dofs = dolfinx.fem.locate_dofs_topological(Vs, fdim, facets)
            gamma = np.zeros(len(self._pressure_field.x.array))
            cell_gamma = self.disc.gamma0 * self.material.E / self.cell_size.x.array[cells]
            for c, g in zip(cells, cell_gamma):
                cd = Vs.dofmap.cell_dofs(c)
                gamma[cd] = np.maximum(gamma[cd], g)
            node = np.empty(len(gamma), dtype=np.int64)
            node[Vs.dofmap.list.reshape(-1)] = geometry_dofmap(self.mesh).reshape(-1)
            self._pressure_data = (dofs, gamma[dofs], node[dofs])
        dofs, gamma, nodes = self._pressure_data
        x = self.mesh.geometry.x[nodes, :2]
        p = np.zeros(len(dofs))
        for plate, b in zip(self.plates, self.plate_positions):
            gap = float(b.value) - x @ np.asarray(plate.normal)
            p = np.maximum(p, gamma * np.maximum(-gap, 0.0))
        f = self._pressure_field
        f.x.array[:] = 0.0
        f.x.array[dofs] = p
        return f

    def area(self) -> float:
        return self.mesh.comm.allreduce(dolfinx.fem.assemble_scalar(self.area_form), op=MPI.SUM)

    def contact_lengths(self) -> list[float]:
        """Length of surface in contact with each plate: the measure of the facet quadrature
        points where the contact pressure is positive (resolution: the quadrature spacing)."""
        comm = self.mesh.comm
        return [comm.allreduce(dolfinx.fem.assemble_scalar(f), op=MPI.SUM) for f in self._width_forms]

    def plate_forces(self) -> list[float]:
        """Force on each plate per unit thickness (integral of the contact pressure)."""
        comm = self.mesh.comm
        return [comm.allreduce(dolfinx.fem.assemble_scalar(f), op=MPI.SUM) for f in self._pressure_forms]
