"""Every run gives the serial answer under mpirun.

Run serially this compares a run with itself on COMM_SELF and COMM_WORLD (size 1);
under ``mpiexec -n 2 python -m pytest -m mpi`` (what ``./dev test`` does) the COMM_WORLD
run is distributed over two ranks and each rank also runs the whole cell alone.
"""

import numpy as np
import pytest

from compaction.compat import MPI
from compaction.observers.history import read_history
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


#: history columns that describe how Newton got there, not the state it got to
NEWTON_PATH = ("wall_time", "failed_iterations", "newton_iterations")


def _nitsche_scene(variant, D, step=None):
    solver = {"initial_increment": step, "max_increment": step} if step else {}
    return with_changes(Scene(), path={"target_density": D}, output={"progress": False},
                        mesh={"size": 0.05, "contact_ratio": 0.25}, solver=solver,
                        contact={"variant": variant, "gamma0": 100.0})


@pytest.mark.mpi
@pytest.mark.parametrize("variant", ["symmetric"])
def test_parallel_nitsche_history_equals_serial(variant, tmp_path_factory):
    """Nitsche's whole history under mpirun is the serial one to 1e-6 (issue 13): every
    column at every increment, relative to the column's largest value. The facet stress
    (facet_stress.py) is rebuilt on each rank's contact cells and its Jacobian product
    B C spans the ranks. (Tried on purpose: building it on the owned cells only changes
    nothing, since exterior facets are integrated on owned cells; columns numbered
    locally instead of globally stop the run with a PETSc error.)
    Fixed steps of 1e-4 (from the start, eighth cell, mesh 0.05, to D = 0.79) so that the
    stepping is decided only by which attempts converge. Measured, serial against 2 ranks:
    symmetric 49 increments, 418 iterations, 4 cut-backs in both runs, largest difference
    4.7e-8 (the penetration; Sigma_m 1.7e-9), the same on the Debian route (OpenMPI,
    PETSc 3.22); plain (by hand; add it to the parameters) 54 / 513 / 7 in both, 5.8e-9.
    Skew is not here: its cut-backs are decided by round-off (51 against 54 increments:
    attempts that stall on a kink of the return map, see the next test), so it is
    compared from one handed state."""
    comm = MPI.COMM_WORLD
    scene = _nitsche_scene(variant, 0.79, step=1e-4)
    base = comm.bcast(str(tmp_path_factory.mktemp("mpi_nitsche")) if comm.rank == 0 else None, root=0)
    parallel = run(scene, f"{base}/parallel", comm)
    serial = run(scene, f"{base}/serial-{comm.rank}", MPI.COMM_SELF)
    assert parallel.complete and serial.complete
    assert (parallel.increments, parallel.cutbacks) == (serial.increments, serial.cutbacks)

    p, s = read_history(parallel.history), read_history(serial.history)
    for key in s:
        if key == "attrs" or key in NEWTON_PATH:
            continue
        scale = max(float(np.max(np.abs(s[key]))), 1e-12)
        worst = float(np.max(np.abs(np.asarray(p[key]) - np.asarray(s[key])))) / scale
        assert worst <= 1e-6, (key, worst)


@pytest.mark.mpi
def test_parallel_nitsche_increment_equals_serial():
    """Skew Nitsche from one state: the cell is compacted serially (each rank alone) to
    D = 0.787, where the contact is closed and plastic, and that state is handed to the
    cell on all ranks (model/handoff.py). There the residual is the serial one, and the
    next three increments (5e-5 each: 7-10 Newton iterations) converge to the same plate
    force, contact width and penetration, to 1e-6 relative; their Newton paths need not
    be the same (in this non-smooth Newton round-off picks the path, not the end point).
    Why not whole histories, as for symmetric and plain: skew's attempts that stall on
    a kink (the line search creeping at a constant residual, then DIVERGED_LINE_SEARCH or
    the iteration limit) are decided by round-off, so with fixed steps of 1e-4 the
    serial and 2-rank runs took 51 and 54 increments to D = 0.79; the stepping differs
    there, not the model."""
    from fe_helpers import residual

    from compaction.model import handoff
    from compaction.simulation import UnitCell, advance, step_control
    from compaction.strain_path import compaction_path

    comm = MPI.COMM_WORLD
    scene = _nitsche_scene("skew", 0.787)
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

