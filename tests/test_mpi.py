"""Every run gives the serial answer under mpirun.

Run serially this compares a run with itself on COMM_SELF and COMM_WORLD (size 1);
under ``mpiexec -n 2 python -m pytest -m mpi`` (what ``./dev test`` does) the COMM_WORLD
run is distributed over two ranks and each rank also runs the whole cell alone.
"""

import pytest

from compaction.compat import MPI
from compaction.scene import Scene, with_changes
from compaction.simulation import run


@pytest.mark.mpi
def test_parallel_history_equals_serial(tmp_path_factory):
    comm = MPI.COMM_WORLD
    scene = with_changes(Scene(), path={"target_density": 0.79}, output={"progress": False},
                         mesh={"size": 0.05, "contact_ratio": 0.25})
    base = comm.bcast(str(tmp_path_factory.mktemp("mpi")) if comm.rank == 0 else None, root=0)
    parallel = run(scene, f"{base}/parallel", comm)
    serial = run(scene, f"{base}/serial-{comm.rank}", MPI.COMM_SELF)
    assert parallel.complete and serial.complete
    p, s = parallel.final, serial.final
    # same increments (the stepping decisions are the same) and the same numbers: LU
    # solves differ only by round-off, so 1e-6 relative (the issue's) is generous
    assert parallel.increments == serial.increments
    for key in ("D", "D_area", "a1", "F1", "Sigma1", "Sigma_m"):
        assert abs(p[key] - s[key]) <= 1e-6 * max(abs(s[key]), 1e-12), (key, p[key], s[key])


@pytest.mark.mpi
def test_parallel_nitsche_increment_equals_serial():
    """The same with symmetric Nitsche contact (facet_stress.py: the facet stress is
    rebuilt on owned and ghost cells, and its Jacobian product B C spans the ranks), from
    one state: the cell is compacted serially (each rank alone) to D = 0.787, where the
    contact is closed and plastic, and that state is handed to the cell on all ranks
    (model/handoff.py). There the residual is the serial one, and the next three
    increments (5e-5 each: 7-10 Newton iterations) converge to the same plate force,
    contact width and penetration, to 1e-6 relative; their Newton paths need not be the
    same (steps of 2e-4 took 29 and 34 iterations, and near the 40-iteration limit one
    of two runs can fail: in this non-smooth Newton round-off picks the path, not the
    end point).
    Why not whole histories, as for the
    penalty: Nitsche's Newton on the plastic cell diverges in some increments and is cut
    back (11 attempts to D = 0.79 here), and whether an attempt near that edge converges
    is decided by round-off, so two runs can take different steps (measured: 45 against
    46 increments to D = 0.79 at the 1e-8 Newton stop); the stepping differs there, not
    the model."""
    from fe_helpers import residual

    from compaction.model import handoff
    from compaction.simulation import UnitCell, advance, step_control
    from compaction.strain_path import compaction_path

    comm = MPI.COMM_WORLD
    scene = with_changes(Scene(), path={"target_density": 0.787}, output={"progress": False},
                         mesh={"size": 0.05, "contact_ratio": 0.25}, contact={"variant": "symmetric", "gamma0": 100.0})
    path, t_start = compaction_path(scene)
    serial = UnitCell(scene, MPI.COMM_SELF)
    advance(serial, path, t_start, step_control(scene))
    state = handoff.gather_state(serial.problem, serial.problem.checkpoint(), MPI.COMM_SELF)
    parallel = UnitCell(scene, comm)
    parallel.problem.restore(handoff.localise(parallel.problem, state))
    try:
        norms = [residual(cell).norm() for cell in (serial, parallel)]
        # the converged residual (~1e-8 sigma_Y R0) to assembly round-off (a rank that
        # skips half its contact cells' facet stress gives 1.5e-6)
        assert abs(norms[1] - norms[0]) <= 1e-11, norms
        t = t_start
        for step in (5e-5, 5e-5, 5e-5):
            t += step
            rows = []
            for cell in (serial, parallel):
                cell.move_plates(path, t)
                cell.problem.du.x.array[:] = 0.0
                cell.problem.apply_dirichlet()
                result = cell.solver.solve()
                assert result.converged, result.reason_name
                cell.problem.commit()
                rows.append((result.iterations, cell.measure(path, t)))
            (its_s, s), (its_p, p) = rows
            for key in ("F1", "a1", "Sigma1", "D_area", "max_penetration"):
                assert abs(p[key] - s[key]) <= 1e-6 * max(abs(s[key]), 1e-12), (key, p[key], s[key])
    finally:
        parallel.destroy()
        serial.destroy()

