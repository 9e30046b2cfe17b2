"""The cubic array of spheres (issue 11): the octant and the 1/48 wedge of a sphere pressed by
rigid frictionless plates, on coarse meshes and short paths (the fast set).

Two runs are shared by most tests, each to D = 0.545 (contact radius a ~ 0.17 R0), at yield
strain 1e-3 (E = 1000 sigma_Y): the octant (three plates, mesh.size 0.2, 3.9k dofs, ~7 s)
and the wedge (one plate, mesh.size 0.15, 2.4k dofs, ~3 s). What they check is exact or
nearly so (volumes, force balance, the 3D measures' definitions, symmetry), or the fully
plastic contact pressure and the octant/wedge agreement, whose tolerances are argued (and
their measured values given) in each test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from compaction.scene import Scene, edit

#: the fast set's scenes (meshes and steps chosen for time, not convergence)
FAST = {"array.kind": "cubic-spheres", "material.yield_strain": 1e-3, "path.target_density": 0.545,
        "output.progress": False}
OCTANT = {**FAST, "mesh.cell": "octant", "mesh.size": 0.2, "mesh.contact_ratio": 0.2}
WEDGE = {**FAST, "mesh.cell": "auto", "mesh.size": 0.15, "mesh.contact_ratio": 0.15}
#: bulk modulus of the fast set's material, K = E / (3 (1 - 2 nu)), in sigma_Y
K_FAST = 1.0 / 1e-3 / (3 * (1 - 2 * 0.3))


def _run(edits, out, comm=None):
    from compaction.observers.history import read_history
    from compaction.simulation import run

    summary = run(edit(Scene(), edits), out) if comm is None else run(edit(Scene(), edits), out, comm)
    assert summary.complete, summary.failure
    return summary, read_history(out / "history.h5")


@pytest.fixture(scope="module")
def octant(tmp_path_factory):
    out = tmp_path_factory.mktemp("octant")
    summary, h = _run({**OCTANT, "output.fields": "densities", "output.densities": (0.545,)}, out)
    return summary, h, out


@pytest.fixture(scope="module")
def wedge(tmp_path_factory):
    return _run(WEDGE, tmp_path_factory.mktemp("wedge"))


def test_octant_volume_is_pi_over_6():
    """The mesh of the octant of a unit sphere has volume pi/6, and the wedge a sixth of it:
    the curved P2 faces carry the sphere to the accuracy of their quadratic interpolation
    (measured -8.2e-5 relative on the octant and -5.1e-5 on the wedge at size 0.3); 2e-4
    is allowed, and a sphere 0.1 % too large (+3e-3 in volume) fails."""
    from compaction.cells.spheres import sphere_cell_mesh
    from compaction.compat import MPI, dolfinx

    import ufl

    for wedge, share in ((False, 1.0), (True, 1.0 / 6.0)):
        mesh = sphere_cell_mesh(1.0, 0.3, 0.3, wedge=wedge, comm=MPI.COMM_SELF).mesh
        volume = dolfinx.fem.assemble_scalar(dolfinx.fem.form(1.0 * ufl.dx(domain=mesh)))
        assert volume == pytest.approx(share * math.pi / 6.0, rel=2e-4), (wedge, volume)


@pytest.mark.parametrize("cell", ["octant", "wedge"])
def test_density_is_eq4_in_3d_and_follows_the_volume(cell, octant, wedge):
    """D in the history is (pi/6) R0^3 / (b1 b2 b3) from the plate positions (exactly), the
    run ends at the target, and D from the deformed volume differs from it only by the
    elastic volume change (plastic flow is isochoric) and the mesh's volume error (< 1e-4
    at these sizes, test above). The particle's mean stress is Sigma_m / D (the average-
    stress theorem), so the elastic change is |Sigma_m| / (D K) < 2 |Sigma_m| / K; the
    bound is that plus 1e-4. Measured: |D_volume / D - 1| up to 1.8e-4 (octant) and
    1.6e-4 (wedge) at the end, where |Sigma_m| / (D K) = 1.6e-4."""
    h = (octant if cell == "octant" else wedge)[1]
    assert abs(h["D"][-1] - 0.545) < 1e-12
    assert np.allclose(h["D"], math.pi / 6 / (h["b1"] * h["b2"] * h["b3"]), rtol=1e-13, atol=0)
    bound = 2 * np.abs(h["Sigma_m"]) / K_FAST + 1e-4
    assert np.all(np.abs(h["D_volume"] / h["D"] - 1) <= bound)


@pytest.mark.parametrize("cell", ["octant", "wedge"])
def test_mean_stress_is_the_cell_average_of_the_stress(cell, octant, wedge):
    """Sigma_m from the plate forces against Sigma_m_volume, tr(sigma) / 3 averaged over the
    cell (virtual work with v = x: every symmetry plane of both pieces passes through the
    centre), at every increment with contact. They differ by the penetration and the Newton
    residual; allowed 1e-3 |Sigma_m| + 1e-4 sigma_Y (``observers.checks``' tolerance in 2D)."""
    h = (octant if cell == "octant" else wedge)[1]
    assert np.all(np.abs(h["Sigma_m_volume"] - h["Sigma_m"]) <= 1e-3 * np.abs(h["Sigma_m"]) + 1e-4)
    assert h["Sigma_m"][-1] < -0.05


def test_hydrostatic_octant_has_three_equal_contacts(octant):
    """The octant is symmetric under the permutations of the axes, its mesh is not: on the
    hydrostatic path the three plate forces agree to the mesh's asymmetry. Over the last
    10 increments (a = 0.13-0.17) they spread by at most 4.5 % (measured, size 0.2); 6 %
    is allowed."""
    h = octant[1]
    F = np.stack([h["F1"], h["F2"], h["F3"]])[:, -10:]
    assert np.all(F > 0)
    spread = (F.max(axis=0) - F.min(axis=0)) / F.mean(axis=0)
    assert np.all(spread < 0.06), spread
    b = np.stack([h["b1"], h["b2"], h["b3"]])
    assert np.allclose(b, b[0], rtol=0, atol=1e-15)


def test_octant_and_wedge_give_the_same_mean_stress(octant, wedge):
    """The 1/48 wedge (sliding planes x = y and y = z, one plate, its force doubled to the
    octant's quarter contact) against the octant (three plates, rollers) on the hydrostatic
    path: Sigma_m averaged over windows of +-0.0025 in D (the forces saw as each contact
    advances facet by facet, at different moments on the two meshes) agree to 1.5 % at
    D = 0.535 and 0.54 and at the end, 0.545. Measured: 0.16 %, 0.42 % and 0.57 %; the two
    coarse meshes differ (the wedge alone moves 0.48 % from size 0.2 to 0.15), so 1.5 % is
    their discretisation, not the issue's converged 0.5 %."""
    o, w = octant[1], wedge[1]
    for D in (0.535, 0.54):
        grid = np.linspace(D - 0.0025, D + 0.0025, 51)
        so = np.mean(np.interp(grid, o["D"], o["Sigma_m"]))
        sw = np.mean(np.interp(grid, w["D"], w["Sigma_m"]))
        assert abs(sw / so - 1) < 0.015, (D, so, sw)
    assert abs(w["Sigma_m"][-1] / o["Sigma_m"][-1] - 1) < 0.015, (o["Sigma_m"][-1], w["Sigma_m"][-1])
    # the wedge's three contacts are one contact and its images
    for k in ("A", "F", "p", "Sigma"):
        assert np.array_equal(w[f"{k}1"], w[f"{k}2"]) and np.array_equal(w[f"{k}1"], w[f"{k}3"]), k


def test_plate_forces_equal_the_bulk_stress_and_define_the_3d_measures():
    """Each plate force (the integral of the contact traction) equals the force the stresses
    inside the particle transmit, -(1/b_i) int sigma_ii dV (the average-stress theorem,
    ``measures3d.BulkPlateForces``), to 1 % (the issue's tolerance), on the octant along a
    general path (three different plates) and on the wedge. Virtual work makes the two
    equal to the Newton tolerance and the penetration (x_i = b_i on the contact): measured
    0.06-0.07 % on the octant, 0.02 % on the wedge. The row's other measures are their definitions: Sigma_i = -F_i / (b_j b_k)
    (the force 4 F_i on the cell face 2 b_j x 2 b_k), p_i = F_i / A_i, a_i = sqrt(4 A_i / pi),
    Sigma_m their mean; along the general path the most compressed direction carries the
    most compressive stress."""
    from compaction.cells.spheres import SphereCell
    from compaction.observers.measures3d import BulkPlateForces
    from compaction.simulation import advance, step_control

    for edits in ({**OCTANT, "mesh.size": 0.3, "mesh.contact_ratio": 0.3, "path.name": "",
                   "path.direction": (-1.0, -0.6, -0.3), "path.target_density": 0.54},
                  {**WEDGE, "path.target_density": 0.535}):
        cell = SphereCell(edit(Scene(), edits))
        try:
            path, t_end = cell.compaction_path()
            advance(cell, path, t_end, step_control(cell.scene))
            row = cell.measure(path, t_end)
            b = path.plate_positions(t_end)
            bulk = BulkPlateForces(cell.problem, cell.wedge).forces(b)
        finally:
            cell.destroy()
        contact = [row["F1"], row["F2"], row["F3"]][: len(bulk)]
        assert min(contact) > 0.01
        assert np.allclose(bulk, contact, rtol=0.01, atol=0), (bulk, contact)
        faces = (b[1] * b[2], b[2] * b[0], b[0] * b[1])
        for i in range(3):
            F, A = row[f"F{i + 1}"], row[f"A{i + 1}"]
            assert row[f"Sigma{i + 1}"] == pytest.approx(-F / faces[i], rel=1e-14)
            assert row[f"p{i + 1}"] == pytest.approx(F / A, rel=1e-14)
            assert row[f"a{i + 1}"] == pytest.approx(math.sqrt(4 * A / math.pi), rel=1e-14)
        assert row["Sigma_m"] == pytest.approx((row["Sigma1"] + row["Sigma2"] + row["Sigma3"]) / 3, rel=1e-14)
        if not cell.wedge:
            assert row["Sigma1"] < row["Sigma2"] < row["Sigma3"] < 0, row


def test_isolated_contact_pressure_is_fully_plastic(wedge):
    """While the contacts are isolated (a / R0 = 0.05-0.15) the mean contact pressure of the
    sphere flattened by a rigid flat is that of a fully plastic contact, 2.6-3.0 sigma_Y, in
    both estimates of the history: p1 = F1 / A1 (facet quadrature area) and p1_nodes (the
    radius read off the surface nodes).

    The band: a flat circular punch on a rigid-perfectly-plastic half-space presses at
    p = 2.84 sigma_Y (Ishlinsky 1944, quoted by Johnson, Contact Mechanics, 1985, Sec. 6.2;
    the axisymmetric counterpart of the plane-strain Prandtl value 2.97), and indentation
    is fully plastic at p ~ 3 sigma_Y, Tabor's hardness (Johnson 1985, Sec. 6.4), once
    E a / (sigma_Y R) exceeds ~40 (here 50-150). The free surface beside the contact lets
    the plastic zone spread, lowering p below 2.84; coarse contact elements raise it (the
    paper's 2D "above 2.97", Sec. 3.2; test_contact_pressure_converges_at_the_papers_yield_strain).
    Measured on this mesh (contact elements 0.0225 R0, benchmarks/results/sphere_contact_pressure.md):
    window means 2.99 (p1) and 2.97 (p1_nodes). p saws as the contact advances node by node,
    so each point is only held to 2.4-3.4."""
    h = wedge[1]
    window = (h["a1"] >= 0.05) & (h["a1"] <= 0.15)
    assert window.sum() >= 5
    for key in ("p1", "p1_nodes"):
        p = h[key][window]
        assert 2.6 <= p.mean() <= 3.0, (key, p.mean())
        assert np.all((p > 2.4) & (p < 3.4)), (key, p)


def test_contact_radius_recovers_a_disc_from_scattered_nodes():
    """``contact_radius`` on nodes scattered in radius and azimuth around a contact disc of
    radius a, the free surface leaving the plate as gap = c (r - a)^2: the sqrt-gap line of
    the two nearest open nodes meets zero at a exactly; without the touching nodes (none at
    the axis) it is 0; with a gap tolerance above every gap, the outermost node."""
    from compaction.observers.measures3d import contact_radius

    rng = np.random.default_rng(3)
    a, c = 0.1734, 2.5
    r = np.concatenate([[0.0], rng.uniform(0.0, 0.4, 300)])
    r = r[(r <= a) | (r > a + 1e-3)]  # open nodes within the tolerance would count as touching
    gap = np.where(r <= a, rng.uniform(-1e-7, 1e-7, r.size), c * (r - a) ** 2)
    assert contact_radius(r, gap, 1e-6) == pytest.approx(a, rel=1e-9)
    assert contact_radius(r, gap + 1.0, 1e-6) == 0.0
    assert contact_radius(r, gap, 1.0) == pytest.approx(r.max())


@pytest.mark.slow
def test_contact_pressure_converges_at_the_papers_yield_strain(tmp_path):
    """At the paper's yield strain 1e-4 the penalty (gamma ~ E / h) is 10x stiffer than in the
    fast set, and on coarse tetrahedra the contact edge is under-resolved: the window-mean
    pressure was 3.3-3.8 sigma_Y there (issue 11's "unexplained" value). It is resolution:
    on contact elements 0.0225 / 0.015 / 0.0105 R0 both estimates fall with every refinement
    (measured p1 3.81 / 3.45 / 3.16, p1_nodes 3.21 / 3.00 / 2.94,
    benchmarks/results/sphere_contact_pressure.md), towards Ishlinsky's 2.84, and on the
    finest the node estimate lies in the fully plastic band 2.6-3.0 (the facet-quadrature
    area, counting only points under positive pressure, lags by one refinement)."""
    from compaction.observers.history import read_history
    from compaction.simulation import run

    means = []
    for size in (0.15, 0.1, 0.07):
        out = tmp_path / f"size{size}"
        summary = run(edit(Scene(), {**WEDGE, "material.yield_strain": 1e-4, "mesh.size": size,
                                     "path.target_density": 0.55}), out)
        assert summary.complete, summary.failure
        h = read_history(out / "history.h5")
        window = (h["a1"] >= 0.05) & (h["a1"] <= 0.15)
        assert window.sum() >= 5
        means.append((h["p1"][window].mean(), h["p1_nodes"][window].mean()))
    p, p_nodes = np.array(means).T
    assert np.all(np.diff(p) < 0) and np.all(np.diff(p_nodes) < 0), means
    assert 2.6 <= p_nodes[-1] <= 3.0, means
    assert p[-1] > p_nodes[-1], means


def test_fields_are_written_on_tetrahedra(octant):
    """output.fields on a 3D run: the XDMF series on the Tetrahedron_10 mesh, one step at
    the asked density, with the six-component stress as a 3x3 tensor, a 3-vector
    displacement and the plastic strain of the contact zones (well past the yield strain
    1e-3 under a fully plastic contact)."""
    import h5py

    out = octant[2]
    text = (out / "fields.xdmf").read_text()
    assert 'TopologyType="Tetrahedron_10"' in text and text.count("<Time ") == 1
    with h5py.File(out / "fields.h5") as f:
        step = f["Step_0"]
        assert step["CellData"]["cauchy_stress"].shape[1] == 9
        eps = step["CellData"]["equivalent_plastic_strain"][...]
        assert eps.max() > 1e-2 and eps.min() >= 0.0
        assert step["PointData"]["displacement"].shape[1] == 3


def test_iterative_solver_gives_the_direct_answer(tmp_path):
    """GMRES-GAMG (with the rigid-body near-nullspace) and MUMPS LU on the same coarse octant:
    the same increments and Newton iterations, and Sigma_m, the contact areas and forces the
    same to 1e-6 relative (the issue's MPI tolerance, used here too). Newton stops on the
    nonlinear residual (1e-5 sigma_Y R0^2) in both and the Krylov tolerance (1e-8) keeps its
    iterates those of LU, so they differ by the last iterate's Newton error (measured
    at most 9e-11 relative over the history; 17-100 Krylov iterations per increment)."""
    edits = {**OCTANT, "mesh.size": 0.3, "mesh.contact_ratio": 0.3, "path.target_density": 0.535}
    _, lu = _run({**edits, "solver.linear_solver": "lu"}, tmp_path / "lu")
    _, it = _run({**edits, "solver.linear_solver": "gmres-gamg"}, tmp_path / "gamg")
    assert np.array_equal(lu["newton_iterations"], it["newton_iterations"])
    assert np.all(lu["linear_iterations"] == lu["newton_iterations"])  # one LU solve per iteration
    newton = it["newton_iterations"] > 0  # (an increment may converge at its first residual)
    assert np.all(it["linear_iterations"][newton] > 3 * it["newton_iterations"][newton])  # it was the Krylov solver
    for key in ("Sigma_m", "A1", "F1", "F2", "F3"):
        assert np.allclose(it[key], lu[key], rtol=1e-6, atol=1e-12), (key, np.max(np.abs(it[key] / lu[key] - 1)))


@pytest.mark.mpi
def test_parallel_3d_run_equals_serial(tmp_path_factory):
    """``run`` on COMM_WORLD (under ``mpiexec -n 2``: the wedge distributed over two ranks)
    gives each rank's serial answer to 1e-6 relative (the issue's tolerance), with the same
    increments (measured on 2 ranks: 2.3e-13 in Sigma_m and F1). Serially this compares
    COMM_WORLD (size 1) with COMM_SELF."""
    from compaction.compat import MPI

    comm = MPI.COMM_WORLD
    edits = {**WEDGE, "path.target_density": 0.535}
    base = comm.bcast(str(tmp_path_factory.mktemp("mpi3d")) if comm.rank == 0 else None, root=0)
    from pathlib import Path

    parallel, hp = _run(edits, Path(base) / "parallel", comm)
    serial, hs = _run(edits, Path(base) / f"serial-{comm.rank}", MPI.COMM_SELF)
    assert parallel.increments == serial.increments
    for key in ("D", "D_volume", "A1", "F1", "Sigma_m", "max_penetration"):
        assert np.allclose(hp[key], hs[key], rtol=1e-6, atol=1e-12), key


@pytest.mark.mpi
def test_sweep_runs_3d_cases(tmp_path_factory):
    """A sweep over 3D scenes: the octant and the wedge of one hydrostatic scene (the path
    given by path.direction) as two cases (the cases are ordered by ``sweep.expected_cost``,
    which has a 3D model: the octant, six times the wedge's cells, runs first). Serially
    both run on the one group; under ``mpiexec -n 2`` on two groups of one rank at once.
    Both complete at the target density with the same Sigma_m to the coarse meshes' 2 %
    (measured 0.2 % at D = 0.53, mesh.size 0.3), and every rank gets the same records."""
    from compaction import sweep
    from compaction.compat import MPI

    comm = MPI.COMM_WORLD
    out = comm.bcast(str(tmp_path_factory.mktemp("sweep3d")) if comm.rank == 0 else None, root=0)
    # the hydrostatic path given as a direction (no path.psi, no name)
    base = edit(Scene(), {**FAST, "mesh.size": 0.3, "mesh.contact_ratio": 0.3, "path.target_density": 0.53,
                          "path.name": "", "path.direction": [-1, -1, -1]})
    assert base.path.direction == (-1, -1, -1)
    octant_scene, wedge_scene = (edit(base, {"mesh.cell": c}) for c in ("octant", "wedge"))
    set_up = 0.05  # the model's fixed part
    assert sweep.expected_cost(octant_scene) - set_up > 3 * (sweep.expected_cost(wedge_scene) - set_up)
    records = sweep.run_sweep(base, {"mesh.cell": ["octant", "wedge"]}, out, comm, ranks_per_case=1,
                              echo=lambda t: None)
    assert [r.status for r in records] == ["done", "done"]
    assert all(abs(r.D - 0.53) < 1e-12 for r in records)
    so, sw = (r.Sigma_m for r in records)
    assert so < 0 and abs(sw / so - 1) < 0.02, (so, sw)
    assert comm.allgather([so, sw]) == [[so, sw]] * comm.size


def test_closed_die_axial_stress_exceeds_the_hydrostatic_mean_stress(tmp_path):
    """Closed-die compaction (E1 = E2 = 0, the x3 plate alone moves) of the octant against
    hydrostatic compaction of the wedge, both on mesh.size 0.3 to D = 0.6: the side plates
    stay at R0 (exactly), the bulging sphere presses on them (F1, F2 > 0), and the axial
    stress -Sigma3 exceeds the hydrostatic -Sigma_m at the same D, as on the square array
    (Sec. 5): measured 0.427 against 0.219 (1.95 times); asserted > 1.3 times. The side forces
    agree to the mesh's asymmetry about the x3 axis (measured 7.3 % at the end; < 20 %)."""
    # on this coarsest mesh (contact facets 0.09 R0) the penalty overlaps the plates by
    # 1.1e-3 R0 at D = 0.53, past the default guard of 1e-3 R0: allowed here (D moves by 0.3 %)
    edits = {**FAST, "mesh.size": 0.3, "mesh.contact_ratio": 0.3, "path.target_density": 0.6,
             "contact.max_penetration": 0.005}
    _, cd = _run({**edits, "path.name": "closed-die"}, tmp_path / "closed-die")
    _, hy = _run({**edits, "path.name": "hydrostatic"}, tmp_path / "hydrostatic")
    assert np.all(cd["b1"] == 1.0) and np.all(cd["b2"] == 1.0) and np.all(np.diff(cd["b3"]) < 0)
    assert cd["F1"][-1] > 0 and cd["F2"][-1] > 0
    assert abs(cd["F1"][-1] / cd["F2"][-1] - 1) < 0.2, (cd["F1"][-1], cd["F2"][-1])
    assert abs(cd["D"][-1] - 0.6) < 1e-12 and abs(hy["D"][-1] - 0.6) < 1e-12
    assert cd["Sigma3"][-1] < 1.3 * hy["Sigma_m"][-1] < 0, (cd["Sigma3"][-1], hy["Sigma_m"][-1])
