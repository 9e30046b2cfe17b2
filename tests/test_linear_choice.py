"""``solver.linear_solver = "auto"``: which linear solver a problem gets (no FE run, fast).

The switch is the measured/extrapolated LU-GAMG crossover of
benchmarks/results/scaling_3d.md (compaction/solver/linear.py): 2D cells always take LU
(MUMPS beats a Krylov solve at every 2D size this project uses), 3D problems LU up to
``ITERATIVE_ABOVE`` dofs and GMRES-GAMG above; an explicit choice is kept.
"""

import re
from pathlib import Path

import pytest

from compaction.solver import linear


@pytest.mark.parametrize("dofs", [10, 100_000, 10_000_000])
def test_2d_cells_take_lu_at_any_size(dofs):
    assert linear.choose("auto", 2, dofs) == "lu"


def test_3d_switches_at_the_crossover():
    n = linear.ITERATIVE_ABOVE
    assert linear.choose("auto", 3, n) == "lu"
    assert linear.choose("auto", 3, n + 1) == "gmres-gamg"


@pytest.mark.parametrize("choice", ["lu", "gmres-gamg"])
def test_an_explicit_choice_is_kept(choice):
    for gdim, dofs in [(2, 10), (3, 10), (3, 10**8)]:
        assert linear.choose(choice, gdim, dofs) == choice


def test_the_switch_is_the_crossover_of_the_table():
    """ITERATIVE_ABOVE within 10 % of the crossover the scaling table states (one rank), so
    that a rerun of the benchmark that moves it fails here until the constant follows."""
    text = (Path(__file__).resolve().parents[1] / "benchmarks" / "results" / "scaling_3d.md").read_text()
    m = re.search(r"crossover \(1 rank\(s\)\): GAMG is faster than LU above about ([\d,]+) dofs", text)
    assert m, "the scaling table states no 1-rank crossover"
    crossover = int(m.group(1).replace(",", ""))
    assert abs(linear.ITERATIVE_ABOVE / crossover - 1) < 0.1, (linear.ITERATIVE_ABOVE, crossover)


def test_gamg_solver_leaves_no_lu_option_unread():
    """A GMRES-GAMG increment solver takes the LU defaults of ``IncrementSolver`` (the factor
    package, MUMPS's ICNTL(8)) out of its prefix of the options database, which PETSc would
    otherwise list as unused at exit. Seen to fail with only the factor package removed (as
    before MUMPS's option was a default): '-compaction_gamg_mat_mumps_icntl_8 0' left."""
    from compaction.compat import PETSc
    from compaction.scene import Scene, with_changes
    from compaction.simulation import UnitCell
    from test_unit_cell import COARSE

    cell = UnitCell(with_changes(Scene(), solver={"linear_solver": "gmres-gamg"}, output={"progress": False},
                                 mesh=COARSE))
    try:
        assert cell.linear_solver == "gmres-gamg"
        prefix = linear.PREFIXES["gmres-gamg"]
        left = [k for k in PETSc.Options().getAll() if k.startswith(prefix + "pc_factor_") or k.startswith(prefix + "mat_mumps_")]
        assert left == [], left
        # not a check (that is above): the preconditioner set up once, as a solve would, so
        # that GAMG reads its levels' options and PETSc lists none of them unused at exit
        s = cell.solver
        x = s.x.duplicate()
        x.set(0.0)
        s._jacobian(None, x, s.A, s.A)
        ksp = s.snes.getKSP()
        ksp.setOperators(s.A)
        ksp.setUp()
    finally:
        cell.destroy()
