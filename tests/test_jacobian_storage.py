"""The serial Jacobian on a dolfinx CSR's arrays (``solver.newton.jacobian_storage``).

The solver's PETSc matrix shares its values with a dolfinx CSR matrix that dolfinx
assembles into. Two things can go wrong: the values differ from PETSc's own assembly, or
PETSc does not see that they changed and its LU factors stay those of an earlier Jacobian
(Newton would then take stale steps, and only converge slower, so no other test would
notice). Runs on the coarse plastic contact state of test_unit_cell.py.
"""

import numpy as np
from mpi4py import MPI

import pytest

from compaction.compat import PETSc, dolfinx
from test_unit_cell import _plastic_contact_state

pytestmark = pytest.mark.skipif(MPI.COMM_WORLD.size > 1, reason="the shared arrays are the serial layout")


def test_jacobian_on_csr_arrays_is_petscs_own_and_refactored():
    """At two iterates (the solved increment and 0.8 x it) the solver's Jacobian equals one
    assembled by dolfinx.fem.petsc into PETSc's own matrix (measured: 0 apart, 1e-14
    allowed), and the solver's LU solve at each is that of a fresh LU of PETSc's own
    matrix (measured: 1.8e-14 and 1.6e-14 of the largest entry; 1e-10 allowed) although
    the matrix object is the same at both. Seen to fail with the A.assemble() after the
    CSR assembly removed: PETSc keeps the first factors, and already the state's own
    compaction fails (DIVERGED_MAX_IT at D = 0.785)."""
    cell = _plastic_contact_state(0.0)
    p, s = cell.problem, cell.solver
    assert s._csr is not None
    ksp = s.snes.getKSP()
    b = s.b.duplicate()
    b.setRandom()
    own = dolfinx.fem.petsc.create_matrix(p.J_form)
    assert s.A.getBlockSizes() == own.getBlockSizes() == (2, 2)
    fresh = PETSc.KSP().create(p.mesh.comm)
    fresh.setType("preonly")
    fresh.getPC().setType("lu")
    solved = p.du.x.petsc_vec.copy()
    for scale in (1.0, 0.8):
        x = solved.copy()
        x.scale(scale)
        s._jacobian(None, x, s.A, s.A)
        own.zeroEntries()
        dolfinx.fem.petsc.assemble_matrix(own, p.J_form, bcs=p.bcs)
        own.assemble()
        d = own.copy()
        d.axpy(-1.0, s.A, structure=PETSc.Mat.Structure.DIFFERENT_NONZERO_PATTERN)
        assert d.norm() <= 1e-14 * own.norm(), (scale, d.norm() / own.norm())
        ksp.setOperators(s.A)
        y, z = b.duplicate(), b.duplicate()
        ksp.solve(b, y)
        fresh.setOperators(own)
        fresh.solve(b, z)
        assert np.abs(y.array - z.array).max() <= 1e-10 * np.abs(z.array).max(), (
            scale, np.abs(y.array - z.array).max() / np.abs(z.array).max())
