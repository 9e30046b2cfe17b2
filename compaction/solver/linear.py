"""The linear solver inside each Newton iteration: MUMPS LU, or GMRES preconditioned by
PETSc's smoothed-aggregation multigrid (GAMG) with the rigid-body near-nullspace.

Why two. LU is exact, needs no tuning and is what the 2D cells use; in 3D its time and
fill grow fast with the number of dofs (on the octant, per Newton iteration on one rank:
~dofs^1.8 and ~dofs^1.2 in memory over 38k-155k dofs, 3.1 GB at 155k), while a multigrid
V-cycle costs O(dofs) (GMRES-GAMG here ~dofs^1.25, its Krylov count growing from 56 to 128
per Newton iteration over 3.7k-155k dofs). The Jacobian is not symmetric (the
updated-Lagrangian geometric terms and the consistent tangent of the rotated stress), so
the Krylov method is GMRES, not CG. GAMG needs the near-nullspace of the operator, the
rigid-body motions (3 in 2D, 6 in 3D), to build coarse spaces that represent them; they
are taken about the current configuration, refreshed with every Jacobian because the mesh
moves.

Which: ``solver.linear_solver`` in the scene, "lu", "gmres-gamg" or "auto". "auto" is LU
for 2D cells (MUMPS on 2D meshes of any size this project uses is faster than a Krylov
solve) and for 3D problems up to ``ITERATIVE_ABOVE`` dofs, GMRES-GAMG above. Where that is
(benchmarks/scaling_3d.py, results in benchmarks/results/scaling_3d.md, octant, one rank):
GMRES-GAMG was slower than MUMPS at every measured size, by 3.9x at 38k dofs, 2.8x at 70k
and 1.8x at 155k (the largest run here: 21 s per Newton iteration for LU, 38 s for GAMG);
the fits over the three largest meshes cross at about 460k dofs, where LU would need
about 11 GB. That crossover is an extrapolation by a factor of three from the largest
measured mesh; ``ITERATIVE_ABOVE`` is set to it. On two ranks (this machine's two cores)
LU was 2.9x and 2.3x faster at 38k and 70k dofs and the fits cross near 660k, a weaker
estimate (its smallest mesh ran under heavier load than the others). On many ranks,
where a V-cycle distributes and a sparse factorisation does not, the crossover would
come down; that is not measured here.

Does it give the direct solver's answer? Newton stops on the nonlinear residual
(solver.force_tolerance), not on the linear one, so an inexact linear solve changes the
iterates, not the converged solution: the Krylov tolerance ``KRYLOV_RTOL`` is tight enough
that the Newton iteration counts, and so the step sequence, stay those of LU
(tests/test_spheres.py compares the two histories).
"""

from __future__ import annotations

import numpy as np

from compaction.compat import PETSc

#: dofs above which "auto" takes GMRES-GAMG in 3D: the crossover of the LU and GAMG fits
#: of benchmarks/results/scaling_3d.md (one rank; extrapolated from 155k dofs, see the
#: module docstring)
ITERATIVE_ABOVE = 460_000

#: relative tolerance of each Krylov solve (on the preconditioned residual)
KRYLOV_RTOL = 1e-8

GAMG_OPTIONS = {
    "ksp_type": "gmres",
    "ksp_gmres_restart": 150,
    "ksp_rtol": KRYLOV_RTOL,
    "ksp_atol": 1e-30,  # the Newton tolerance, not an absolute Krylov one, decides
    "ksp_max_it": 1000,
    "ksp_norm_type": "unpreconditioned",
    "pc_type": "gamg",
    "pc_gamg_type": "agg",
    "pc_gamg_agg_nsmooths": 1,
    "pc_gamg_threshold": 0.02,
    "pc_gamg_coarse_eq_limit": 1000,
    "mg_levels_ksp_type": "chebyshev",
    "mg_levels_pc_type": "jacobi",
    "mg_levels_ksp_max_it": 3,
    "mg_levels_ksp_chebyshev_esteig_steps": 20,
}


def choose(choice: str, gdim: int, dofs: int) -> str:
    """"lu" or "gmres-gamg" for ``solver.linear_solver = choice`` on a problem of ``dofs``."""
    if choice != "auto":
        return choice
    return "gmres-gamg" if gdim == 3 and dofs > ITERATIVE_ABOVE else "lu"


def rigid_body_modes(V) -> PETSc.NullSpace:
    """The rigid-body motions of the mesh of ``V`` as it stands (translations and the
    rotations about the origin), orthonormalised: GAMG's near-nullspace."""
    from compaction.compat import create_vector

    gdim = V.mesh.geometry.dim
    bs = V.dofmap.index_map_bs
    n_owned = V.dofmap.index_map.size_local
    x = V.tabulate_dof_coordinates()[:n_owned]
    rotations = [(0, 1)] if gdim == 2 else [(0, 1), (1, 2), (2, 0)]
    vecs = []
    for k in range(gdim + len(rotations)):
        v = create_vector(V)
        a = np.zeros((n_owned, bs))
        if k < gdim:
            a[:, k] = 1.0
        else:
            i, j = rotations[k - gdim]
            a[:, i], a[:, j] = -x[:, j], x[:, i]
        v.array[:] = a.reshape(-1)
        vecs.append(v)
    for k, v in enumerate(vecs):  # Gram-Schmidt (collective dots)
        for u in vecs[:k]:
            v.axpy(-v.dot(u), u)
        v.scale(1.0 / v.norm())
    return PETSc.NullSpace().create(vectors=vecs, comm=V.mesh.comm)


#: PETSc options prefix of each kind. PETSc's options database is global and keeps what
#: is set in it, so a GAMG solver's options under the LU solvers' prefix would stay there
#: for every later solver of the process (a preonly KSP then refuses the unpreconditioned
#: norm); under their own prefix they meet only other GAMG solvers, which set the same keys.
PREFIXES = {"lu": "compaction_", "gmres-gamg": "compaction_gamg_"}


def increment_solver(problem, kind: str, options: dict, tangent_hardening: float = 0.0,
                     factorisation_reuse: int = 0):
    """The ``IncrementSolver`` of ``problem`` with the linear solver ``kind`` ("lu" or
    "gmres-gamg") under the Newton ``options`` (which may override the linear ones), and
    Newton's ``tangent_hardening`` and ``factorisation_reuse`` (``solver.newton``; the
    latter with LU only)."""
    from compaction.solver.newton import IncrementSolver

    if kind == "lu":  # IncrementSolver's defaults are LU: nothing added
        return IncrementSolver(problem, options, tangent_hardening=tangent_hardening,
                               factorisation_reuse=factorisation_reuse)
    prefix = PREFIXES[kind]
    solver = IncrementSolver(problem, {**GAMG_OPTIONS, **options}, prefix=prefix,
                             tangent_hardening=tangent_hardening)
    # IncrementSolver's LU defaults that GAMG does not read (the factor package, MUMPS's
    # settings): out of the database, or PETSc lists them as unused at exit
    from compaction.solver.newton import DEFAULT_OPTIONS

    for key in (k for k in DEFAULT_OPTIONS if k.startswith(("pc_factor_", "mat_mumps_"))):
        if key not in options:
            PETSc.Options().delValue(prefix + key)
    configure(solver, problem, kind)
    return solver


def configure(solver, problem, kind: str) -> None:
    """Give the ``IncrementSolver`` of ``problem`` what ``kind`` needs beyond its PETSc
    options: for GAMG the near-nullspace, rebuilt with every Jacobian about the current
    (moved) mesh."""
    if kind != "gmres-gamg":
        return
    assemble = solver._jacobian

    def jacobian(snes, x, A, P):
        assemble(snes, x, A, P)
        A.setNearNullSpace(rigid_body_modes(problem.V))

    solver.snes.setJacobian(jacobian, solver.A)
