"""Newton's tangent hardening for N = 0 (``solver.tangent_hardening``, model/material.py).

The residual must not depend on it (so Newton converges to the same solution), the
Jacobian it gives must differ from the consistent tangent (or it does nothing) and be the
derivative of the hardened material's residual about the iterate, and after a
solve the Jacobian form must be the consistent tangent again (the Taylor test of
test_unit_cell.py runs on a cell that has just been solved). Runs on the coarse mesh of
test_unit_cell.py at D = 0.79: a plastic zone under an active contact.
"""

import numpy as np
import pytest

from compaction.strain_path import compaction_path
from test_unit_cell import _plastic_contact_state, second_order_levels, taylor_remainders


@pytest.fixture(scope="module")
def cell():
    c = _plastic_contact_state(0.0)
    c.solved_du = c.problem.du.x.array.copy()
    return c


def _short_iterate(cell):
    """du at 0.9 x the solved increment (a residual that is not small), as SNES's vector."""
    p = cell.problem
    p.du.x.array[:] = 0.9 * cell.solved_du
    p.du.x.scatter_forward()
    return p.du.x.petsc_vec.copy()


def _residual_array(cell, x):
    b = cell.solver.residual(x)
    out = b.array.copy()
    b.destroy()
    return out


def test_residual_does_not_see_the_tangent_hardening(cell):
    """At a plastic contact state the residual with alpha = 0.3 is the residual with
    alpha = 0 to round-off, at an iterate short of the solution (0.9 x the solved
    increment): the residual form is the one with alpha = 0 (increment._setup_forms).
    Measured: 0 against a largest entry of 4.8e-3 (1e-12 of it allowed). With the form
    left with alpha (and q_tr*, which is never filled) seen to fail: the module's own
    solve fails then."""
    state = cell.problem.state
    x = _short_iterate(cell)
    r0 = _residual_array(cell, x)
    state.set_tangent_hardening(0.3)
    try:
        r1 = _residual_array(cell, x)
    finally:
        state.set_tangent_hardening(0.0)
    scale = np.abs(r0).max()
    assert scale > 0
    assert np.abs(r1 - r0).max() <= 1e-12 * scale, np.abs(r1 - r0).max() / scale


def test_the_hardened_tangent_is_not_the_consistent_one(cell):
    """With alpha = 0.1 set, the Taylor remainder of the Jacobian is first order (the
    tangent differs at the plastic points: it does something); with alpha back at 0, the
    same test is second order over at least 4 halvings, as in test_unit_cell.py. Measured:
    the longest second-order run 0 with alpha = 0.1 (ratios 2.00 from the 4th level; 1
    with alpha = 0.01 or 1e-3, whose first-order error shows from the 5th and 8th level)
    and 6 with alpha = 0."""
    state = cell.problem.state
    _short_iterate(cell)
    state.set_tangent_hardening(0.1)
    try:
        hardened = taylor_remainders(cell)
    finally:
        state.set_tangent_hardening(0.0)
    assert second_order_levels(hardened) < 4, hardened[:-1] / hardened[1:]
    exact = taylor_remainders(cell)
    assert second_order_levels(exact) >= 4, exact[:-1] / exact[1:]


def test_the_hardened_tangent_is_the_derivative_of_the_hardened_material(cell):
    """The Jacobian with alpha = 0.1 is the exact derivative of the residual of a material
    with the hardening H = 3 mu alpha about the iterate: the residual form with q_tr* a
    field frozen at the iterate's trial Mises stress, which at the iterate equals the exact
    residual. So the Jacobian form's replacement of q_tr* by q_tr(du) after
    differentiation (increment._setup_forms) gives what the module docstring says: the
    exact dp's value with the hardened slope. Measured at 0.9 x the solved increment:
    second order over 6 halvings (ratios 3.996-3.999); the hardened residual 2.9e-15 of
    the exact one's largest entry from it (1e-12 allowed). Seen to fail with the
    compensating term dropped (dp / (1 + alpha) alone: the residuals apart) and with q_tr*
    replaced before differentiation (the Jacobian the consistent tangent: no second order
    against the hardened residual; test_the_hardened_tangent_is_not_the_consistent_one
    fails too)."""
    from compaction.compat import PETSc, dolfinx

    p, s = cell.problem, cell.solver
    st, coll = p.state, p.collocation
    hardened = dolfinx.fem.form(p._tangent_F)

    def hardened_residual(x, b):
        x.copy(p.du.x.petsc_vec)
        p.du.x.scatter_forward()
        with b.localForm() as b_local:
            b_local.set(0.0)
        dolfinx.fem.petsc.assemble_vector(b, hardened)
        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        dolfinx.fem.petsc.set_bc(b, p.bcs, x, -1.0)

    x = _short_iterate(cell)
    coll.assign(st.frozen.q_trial_symbol, coll.evaluate(p._q_trial))  # q_tr* frozen at x
    st.frozen.q_trial_symbol.x.scatter_forward()
    st.set_tangent_hardening(0.1)
    try:
        exact, frozen = _residual_array(cell, x), s.b.duplicate()
        hardened_residual(x, frozen)
        scale = np.abs(exact).max()
        assert np.abs(frozen.array - exact).max() <= 1e-12 * scale, np.abs(frozen.array - exact).max() / scale
        r = taylor_remainders(cell, residual=hardened_residual)
    finally:
        st.set_tangent_hardening(0.0)
        p.du.x.array[:] = cell.solved_du
        p.du.x.scatter_forward()
    assert second_order_levels(r) >= 4, r[:-1] / r[1:]


def test_same_increment_same_solution_and_alpha_reset(cell):
    """One increment (1e-4) from the same state, solved with tangent_hardening 0 and
    0.005: both converge to the same displacement increment, and after each solve alpha
    is 0 again. Measured: 1.5e-10 of the increment's largest entry apart on the pip route
    (dolfinx 0.11), 13 Newton iterations each, the last two residuals 3.1e-7 -> 9.0e-10
    and 5.2e-8 -> 7.5e-10; 1.1e-7 on the Debian route (dolfinx 0.9, PETSc 3.22: 19 and 17
    iterations). 1e-6 allowed, as in the MPI tests: each run stops within the Newton
    tolerance (1e-8 sigma_Y R0 on the forces), and the perfectly plastic flow modes have
    little stiffness, so two stops that close in force can be that far apart in du."""
    p, s = cell.problem, cell.solver
    path, t_end = compaction_path(cell.scene)  # the state is committed at t_end
    start, default = p.checkpoint(), s.tangent_hardening
    results = {}
    for th in (0.0, 0.005):
        p.restore(start)
        s.tangent_hardening = th
        cell.move_plates(path, t_end + 1e-4)
        p.du.x.array[:] = 0.0
        p.apply_dirichlet()
        r = s.solve()
        assert r.converged, (th, r.reason_name)
        assert float(p.state.frozen.tangent_alpha.value) == 0.0
        results[th] = (p.du.x.array.copy(), r.iterations, r.residual_norms)
    s.tangent_hardening = default
    p.restore(start)
    # the hardened tangent was used: the first Newton step differs (residual 0.1437 against
    # 0.1413 after it, measured); an alpha never set would give the same norms to round-off
    n0, n1 = results[0.0][2][1], results[0.005][2][1]
    assert abs(n1 / n0 - 1) > 1e-6, (n0, n1)
    a, b = results[0.0][0], results[0.005][0]
    assert np.abs(a - b).max() <= 1e-6 * np.abs(a).max(), (np.abs(a - b).max() / np.abs(a).max(), results[0.0][1], results[0.005][1])


def test_tangent_hardening_with_penalty_contact_only():
    """Nitsche takes the consistent tangent (scene.newton_tangent_hardening: with the hardened
    one a 2-rank Nitsche history's cut-backs differed from the serial one's)."""
    from compaction.scene import Scene, newton_tangent_hardening, with_changes

    assert newton_tangent_hardening(Scene()) == Scene().solver.tangent_hardening > 0
    for variant in ("symmetric", "skew", "plain"):
        assert newton_tangent_hardening(with_changes(Scene(), contact={"variant": variant, "gamma0": 100.0})) == 0.0
