"""A state handed from one cell to another (compaction.model.handoff) and the mirrored
quarter cell (compaction.mesh.mirrored_quarter_cell) it is handed to after a hydrostatic
precompaction on the eighth cell (compaction.probe.procedure.quarter_cell).

What must hold: the mirrored mesh is the eighth cell's mesh plus its exact mirror image;
a handed-over state is the same state, so the new cell measures the same stresses and is
in equilibrium (its residual is the converged one, not a jump); and under MPI the state
moves between partitions unchanged."""

import numpy as np
import pytest
import ufl

from compaction.compat import MPI, dolfinx, geometry_dofmap
from compaction.mesh import SURFACE, SYMMETRY_X, SYMMETRY_Y, mirrored_quarter_cell, unit_cell
from compaction.model import handoff
from compaction.probe.procedure import precompact, quarter_cell
from compaction.probe.settings import probe_scene
from compaction.scene import Scene, with_changes
from compaction.strain_path import StrainPath
from fe_helpers import residual

SIZE, RATIO = 0.1, 0.5


def _cells_by_original_index(mesh) -> np.ndarray:
    """Every cell's node coordinates, (cells, nodes, 3), by original index, on every rank."""
    n = mesh.topology.index_map(mesh.topology.dim).size_local
    g = mesh.geometry.x[np.asarray(geometry_dofmap(mesh))[:n]]
    idx = np.asarray(mesh.topology.original_cell_index)[:n]
    parts = mesh.comm.allgather((idx, g))
    out = np.full((sum(len(i) for i, _ in parts),) + g.shape[1:], np.nan)
    for i, part in parts:
        out[i] = part
    return out


@pytest.mark.mpi
def test_mirrored_quarter_cell_is_the_eighth_cell_and_its_image():
    """Cells 0..m-1 are the eighth cell's, node for node; cell m + i is cell i reflected
    in y = x (x <-> y), same local node order; the area is that of the quarter disk to the
    P2 geometry's error; the facet tags are the quarter cell's (x = 0 the image of y = 0)."""
    comm = MPI.COMM_WORLD
    quarter = mirrored_quarter_cell(1.0, SIZE, RATIO, 2, comm)
    eighth = unit_cell(1.0, SIZE, RATIO, True, 2, MPI.COMM_SELF)
    Q, E = _cells_by_original_index(quarter.mesh), _cells_by_original_index(eighth.mesh)
    m = len(E)
    assert len(Q) == 2 * m and not quarter.eighth
    assert np.array_equal(Q[:m], E)
    assert np.array_equal(Q[m:], E[:, :, [1, 0, 2]])
    area = comm.allreduce(dolfinx.fem.assemble_scalar(dolfinx.fem.form(1.0 * ufl.dx(domain=quarter.mesh))))
    assert abs(area - np.pi / 4) < 1e-6  # P2 arcs of chord 0.1: error ~ h^4 / R^3
    count = {tag: comm.allreduce(len(quarter.facet_tags.find(tag))) for tag in (SURFACE, SYMMETRY_X, SYMMETRY_Y)}
    e_count = {tag: len(eighth.facet_tags.find(tag)) for tag in (SURFACE, SYMMETRY_Y)}
    assert count[SYMMETRY_X] == count[SYMMETRY_Y] == e_count[SYMMETRY_Y]
    assert count[SURFACE] == 2 * e_count[SURFACE]


def _given_scene(N=0.0):
    """A hydrostatic scene as a user gives it (mesh.cell "auto": the eighth cell)."""
    return with_changes(Scene(), path={"target_density": 0.80}, mesh={"size": SIZE}, material={"N": N},
                        output={"progress": False})


def _scene(N=0.0):
    return probe_scene(_given_scene(N))  # as probe_yield_surface passes it on


@pytest.mark.mpi
@pytest.mark.parametrize("N", [0.0, 0.3])
def test_eighth_cell_state_handed_to_the_mirrored_quarter_is_the_same_state(N):
    """Precompact the eighth cell (on all ranks), hand its state to the mirrored quarter
    cell (one rank): the quarter measures the eighth's Sigma1 = Sigma2, D and plate force
    (to round-off), and it is in equilibrium: its residual at the handed state is at the
    level of the eighth's converged one (the Newton tolerance, 1e-8 sigma_Y R0), not the
    O(1e-2) of a state that is not one (a reflection that forgets to swap sigma_xx and
    sigma_yy gives 0.3; see the mutation below). N = 0.3 carries the frozen return too."""
    comm = MPI.COMM_WORLD
    scene = _scene(N)
    pre = precompact(scene, comm, eighth=True)
    path = StrainPath.between(pre.cell.R0, np.array(pre.cell.plate_positions()), (0.0, 0.0))
    loaded = pre.cell.measure(path, 0.0)
    cell = quarter_cell(pre, scene, True, comm, MPI.COMM_SELF)
    try:
        row = cell.measure(path, 0.0)
        for key in ("Sigma1", "Sigma2", "D", "F1", "F2"):
            assert row[key] == pytest.approx(loaded[key], rel=1e-9, abs=1e-12), key
        assert row["Sigma1"] == pytest.approx(row["Sigma2"], rel=1e-12)
        assert residual(cell).norm() < 1e-7  # 10 x the Newton tolerance
        # the total displacement is the mesh motion: x = X + u at every node (u mirrored too)
        fresh = mirrored_quarter_cell(1.0, SIZE, RATIO, 2, MPI.COMM_SELF).mesh
        P = cell.problem
        motion = (P.mesh.geometry.x - fresh.geometry.x)[P._node_of_dof, :2].reshape(-1)
        assert np.abs(motion - P.u.x.array).max() < 1e-12
        assert np.abs(P.u.x.array).max() > 1e-3
    finally:
        cell.destroy()


def test_a_reflection_that_does_not_swap_the_stress_leaves_the_quarter_out_of_equilibrium(monkeypatch):
    """The mutation of the test above, kept: with sigma_xx and sigma_yy not swapped in the
    image cells, the handed state is far from equilibrium. Shows the residual check sees a
    wrong reflection."""
    original = handoff.mirrored_across_diagonal

    def unswapped(state, target):
        out = original(state, target)
        m = len(state.geometry)
        arrays = dict(out.arrays)
        arrays["sigma"] = np.concatenate([state.arrays["sigma"], state.arrays["sigma"]])[: 2 * m]
        return handoff.CellwiseState(out.geometry, arrays, out.plate_positions)

    import compaction.probe.procedure as procedure

    monkeypatch.setattr(procedure, "mirrored_across_diagonal", unswapped)
    scene = _scene()
    pre = precompact(scene, MPI.COMM_SELF, eighth=True)
    cell = quarter_cell(pre, scene, True, MPI.COMM_SELF, MPI.COMM_SELF)
    try:
        assert residual(cell).norm() > 1e-3
    finally:
        cell.destroy()


@pytest.mark.mpi
def test_state_moves_between_partitions_unchanged():
    """A quarter-cell state gathered from all ranks and localised on one rank, then
    gathered again: the same cellwise arrays, bit for bit (no value is lost or taken from
    a stale ghost), and the one-rank cell measures what the distributed one did."""
    from compaction.simulation import UnitCell

    comm = MPI.COMM_WORLD
    scene = _scene()
    pre = precompact(scene, comm, eighth=False)
    source = pre.cell
    state = handoff.hand_over(source.problem, source.problem.checkpoint(), comm, comm)
    path = StrainPath.between(source.R0, np.array(source.plate_positions()), (0.0, 0.0))
    before = source.measure(path, 0.0)
    target = UnitCell(scene, MPI.COMM_SELF)
    try:
        target.problem.restore(handoff.localise(target.problem, state))
        again = handoff.gather_state(target.problem, target.problem.checkpoint(), MPI.COMM_SELF)
        assert np.array_equal(again.geometry, state.geometry)
        for name, values in state.arrays.items():
            assert np.array_equal(again.arrays[name], values), name
        after = target.measure(path, 0.0)
        for key in ("Sigma1", "Sigma2", "D", "a1", "a2"):
            assert after[key] == pytest.approx(before[key], rel=1e-10, abs=1e-13), key
    finally:
        target.destroy()
        source.destroy()


def test_hydrostatic_yield_surface_is_mirror_symmetric(tmp_path):
    """On the mirrored quarter cell the precompact is exactly symmetric about y = x, so the
    probes at psi and 90 - psi are mirror images: run both (``mirror=False``), the probe at
    90 - psi is the one at psi with the indices 1 and 2 swapped, in every column of every
    increment, to the Newton tolerance: 1e-7 of the column's scale allowed, 1.0e-9 measured
    here (mesh 0.1, the worst column being the tangent, a difference quotient over steps of
    up to 4e-5; the Newton counts were equal too). Yield points measured 1e-10 apart at mesh 0.05;
    the gmsh quarter cell's mesh is not symmetric, and its points differed by 0.3 %.
    That is what lets the default (``mirror=True``) run only one of each pair: its
    images must be these computed probes, and its file must say which they are."""
    from compaction.probe import ProbeSettings, probe_yield_surface, read_yield_surface
    from compaction.probe.procedure import mirrored_probe

    angles = (-60.0, 0.0, 30.0, 60.0, 90.0, 150.0)
    both = probe_yield_surface(_given_scene(), tmp_path / "both", ProbeSettings(angles=angles, mirror=False),
                               MPI.COMM_SELF)
    assert both.complete and all(p.mirror_of is None for p in both.probes)
    run = {p.psi: p for p in both.probes}
    for psi in (-60.0, 0.0, 30.0):
        a, b = run[psi].yield_point, run[90.0 - psi].yield_point
        assert abs(a.Sigma1 - b.Sigma2) < 1e-7 and abs(a.Sigma2 - b.Sigma1) < 1e-7, psi
        # the same row, and the crossing interpolated between rows to the same 1e-7
        assert a.index == b.index and abs(a.t - b.t) < 1e-7 * a.t, (psi, a, b)
        image = mirrored_probe(run[psi], 90.0 - psi)
        assert image.history.keys() == run[90.0 - psi].history.keys()
        for col, v in image.history.items():
            w = run[90.0 - psi].history[col]
            if col in ("newton_iterations", "cutbacks"):
                continue  # equal as measured, but round-off may change a count by one; t is checked
            err = np.nanmax(np.abs(v - w)) if len(v) else 0.0
            assert v.shape == w.shape and err < 1e-7 * max(1.0, np.nanmax(np.abs(w))), (psi, col, err)

    mirrored = probe_yield_surface(_given_scene(), tmp_path / "mirrored", ProbeSettings(angles=angles), MPI.COMM_SELF)
    assert mirrored.complete
    assert [p.psi for p in mirrored.probes] == list(angles)
    for p in mirrored.probes:
        assert p.mirror_of == (90.0 - p.psi if p.psi > 45 else None), p.psi
        y, ref = p.yield_point, run[p.psi].yield_point
        assert abs(y.Sigma1 - ref.Sigma1) < 1e-7 and abs(y.Sigma2 - ref.Sigma2) < 1e-7, p.psi
        assert y.index == ref.index and abs(y.t - ref.t) < 1e-7 * ref.t, p.psi
    data = read_yield_surface(mirrored.path)
    assert sorted(data["probes"]) == sorted(angles)  # the images are in the file too
    pts = data["yield_points"]
    assert np.array_equal(np.nan_to_num(pts["mirror_of"], nan=-1.0), [-1, -1, -1, 30, 0, -60])
    assert np.allclose(pts["Sigma1"], [run[psi].yield_point.Sigma1 for psi in angles], atol=1e-7, rtol=0)
