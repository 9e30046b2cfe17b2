"""Nitsche contact on the plastic unit cell (issue 13; compaction/model/facet_stress.py).

The facet stress is the cells' current stress extrapolated, so (a) an increment restarts
from the converged residual, (b) the tangent, with its (dF/dS)(dS/du) part, is exact,
(c) the answer is the penalty's with far less penetration, (d) the elastic Hertz contact
and Prandtl's flat-punch start still come out, (e) the yield-surface probe runs with it.
Coarse meshes and D <= 0.80 keep each test within about a minute. Whole runs of every
path and variant: benchmarks/restart_residual.py and benchmarks/contact_methods.py.
"""

import math

import numpy as np
import pytest
import ufl

from compaction.compat import dolfinx
from compaction.mesh import SURFACE
from compaction.model import contact
from compaction.scene import Scene, with_changes
from compaction.simulation import UnitCell, advance, run, step_control
from compaction.strain_path import compaction_path
from fe_helpers import kink_cells, perturbation_off, residual

PRANDTL = (2 + math.pi) / math.sqrt(3)
COARSE = {"size": 0.05, "contact_ratio": 0.25}
NITSCHE = {"gamma0": 100.0}


def _scene(variant, D=0.80, path="hydrostatic", N=0.0, mesh=COARSE):
    contact = {"variant": variant, **(NITSCHE if variant != "penalty" else {})}
    return with_changes(Scene(), material={"N": N}, path={"name": path, "target_density": D},
                        output={"progress": False}, mesh=mesh, contact=contact)


def _compacted(scene):
    cell = UnitCell(scene)
    path, t_end = compaction_path(scene)
    advance(cell, path, t_end, step_control(scene))
    return cell, path, t_end


# --------------------------------------------------------------------------- (a) restart


@pytest.mark.parametrize("variant, path, N", [("symmetric", "closed-die", 0.0), ("skew", "hydrostatic", 0.0),
                                              ("plain", "closed-die", 0.3)])
def test_increment_restarts_from_the_converged_residual(variant, path, N):
    """After commit (mesh moved, du = 0, plates where they were) the residual equals the
    converged residual of the increment to round-off. Closed die: quarter cell, two
    plates; hydrostatic: eighth cell, with the sliding-line penalty on y = x integrated
    over the current line. Measured (D = 0.795, one increment of 2e-4): |b_start - b_conv|
    = 8e-11 (closed die) and 1.0e-9 (eighth: the line penalty 1e3 E / h times the
    round-off of x . m), with |b_conv| = 7e-7 and 6e-6. Without the surface stretch on the
    sliding line (mutation, Discretisation.sliding_on_current_line = False) the eighth
    cell's difference is 1.2e-8; with the old facet stress (extrapolated history) ~1e-2.
    With the increment of 5e-5 now used (2e-4 failed to converge for skew from the
    dolfinx 0.9 state; the step is not what is tested), at the 1e-8 Newton stop:
    8.2e-11 (closed die) and 7.2e-10 (eighth). Plain (theta = 0) with N = 0.3 (the frozen
    linearisation of the return is refreshed at du = 0 after the commit), closed die:
    9.1e-11 (|b_conv| = 4.6e-11).
    Whole runs, every increment, every variant and path: benchmarks/restart_residual.py."""
    cell, path_, t_end = _compacted(_scene(variant, D=0.795, path=path, N=N))
    s = cell.solver
    cell.move_plates(path_, t_end + 5e-5)
    assert s.solve().converged
    x = s.x.copy()
    b_conv = residual(cell, x)
    cell.problem.commit()
    z = x.duplicate()
    z.set(0.0)
    b_start = residual(cell, z)
    b_start.axpy(-1.0, b_conv)
    assert b_start.norm() < 3e-9, (b_start.norm(), b_conv.norm())


# --------------------------------------------------------------------------- (b) Taylor


def nitsche_kink_cells(cell, margin):
    """Cells with a surface facet where Nitsche's switch R_-(sigma_nn + gamma g) of a plate
    may flip under a perturbation: somewhere on the facet's quadrature points the argument
    sigma_nn + gamma g is within ``margin`` of zero (per cell: the measure of points with
    argument < -margin differs from that with argument < +margin). Also returns the
    number of cells with a closed facet (every point in contact, outside the margin)."""
    p = cell.problem
    mesh = p.mesh
    w = ufl.TestFunction(dolfinx.fem.functionspace(mesh, ("DG", 0)))
    n = ufl.FacetNormal(mesh)
    x = ufl.SpatialCoordinate(mesh) + p.du
    ds = p._ds(SURFACE)

    def measure(expr):
        return dolfinx.fem.assemble_vector(dolfinx.fem.form(expr * w * ds)).array.copy()

    length = measure(ufl.as_ufl(1.0))
    near = np.zeros(len(length), dtype=bool)
    closed = np.zeros(len(length), dtype=bool)
    for plate, b in zip(p.plates, p.plate_positions):
        e = ufl.as_vector(plate.normal)
        snn = contact.traction_normal_stress(p.facet_stress.tensor, contact.current_normal(p.du, n), e)
        arg = snn + p.disc.gamma0 * p.material.E / p.cell_size * contact.gap(x, b, e)
        below = measure(ufl.conditional(ufl.lt(arg, -margin), 1.0, 0.0))
        above = measure(ufl.conditional(ufl.lt(arg, margin), 1.0, 0.0))
        switching = ~np.isclose(below, above, rtol=0, atol=1e-14)
        near |= switching
        closed |= (length > 0) & np.isclose(below, length, rtol=1e-12, atol=0) & ~switching
    return near, int((closed & ~near).sum())


def nitsche_taylor_remainders(cell, scale=1e-9, levels=12):
    """|F(x + e d) - F(x) - e J d| for e = 2^-k at the solved increment x: d normal random
    times ``scale`` R0, zero on the Dirichlet dofs and on the cells near a yield kink
    (fe_helpers.kink_cells) or Nitsche's contact switch (``nitsche_kink_cells``). Margins,
    2.5x what d can do: it moves a node by < 5 scale, so a strain by < 5 scale / h_min and
    the trial stress by E times that (4e-3 sigma_Y at scale 1e-9, h_min = 0.0125), and
    gamma g by < 5 scale gamma0 E / h_min (0.4 sigma_Y)."""
    p, s = cell.problem, cell.solver
    x = p.du.x.petsc_vec.copy()
    b0 = residual(cell, x)
    s._jacobian(None, x, s.A, s.A)
    h_min = float(p.cell_size.x.array.min())
    E = p.material.E
    near_yield, kept = kink_cells(cell, yield_margin=2.5 * 5 * scale * E / (h_min * p.material.hardening.sigma_Y),
                                  gap_margin=0.0)
    near_switch, closed = nitsche_kink_cells(cell, margin=2.5 * 5 * scale * p.disc.gamma0 * E / h_min)
    assert kept["plastic_cells"] >= 100 and closed >= 2, (kept, closed)
    near = near_yield | near_switch
    d = perturbation_off(p, near, x, scale)
    Jd = x.duplicate()
    s.A.mult(d, Jd)

    def remainder(eps):
        xe = x.copy()
        xe.axpy(eps, d)
        return np.linalg.norm(residual(cell, xe).array - b0.array - eps * Jd.array)

    return np.array([remainder(2.0**-k) for k in range(levels)])


def second_order_levels(r):
    """Longest run of consecutive halvings with remainder ratio 4 +- 10 %."""
    best = run_ = 0
    for ok in (r[:-1] / r[1:] > 3.6) & (r[:-1] / r[1:] < 4.4):
        run_ = run_ + 1 if ok else 0
        best = max(best, run_)
    return best


def _plastic_nitsche_state(N, variant="symmetric"):
    """The quarter cell, closed die, at D = 0.795 plus one solved increment: a plastic zone
    under a closed Nitsche contact."""
    cell, path, t_end = _compacted(_scene(variant, D=0.795, path="closed-die", N=N))
    cell.move_plates(path, t_end + 1e-5)
    assert cell.solver.solve().converged
    return cell


@pytest.mark.parametrize("N", [0.0, 0.3])
def test_nitsche_tangent_is_exact_taylor_test(N):
    """Ratio 4 per halving over >= 4 consecutive halvings, the facet stress's Jacobian
    (dF/dS)(dS/du) included. Measured (scale 1e-9, 12 levels): ratios 4.00 over 6
    consecutive levels for N = 0 and N = 0.3, then the round-off floor (4e-11) from the
    7th. Dropping that term (test below) gives 2.00 at every level."""
    r = nitsche_taylor_remainders(_plastic_nitsche_state(N))
    assert second_order_levels(r) >= 4, (r[:-1] / r[1:], r)


def test_taylor_test_fails_without_the_facet_stress_jacobian(monkeypatch):
    """The mutation the test above must catch: J without (dF/dS)(dS/du)."""
    cell = _plastic_nitsche_state(0.0)
    monkeypatch.setattr(type(cell.problem.facet_stress), "add_jacobian", lambda self, A: None)
    r = nitsche_taylor_remainders(cell)
    assert second_order_levels(r) < 4, (r[:-1] / r[1:], r)


# --------------------------------------------------------------------------- (c) penalty


@pytest.fixture(scope="module")
def hydrostatic_runs(tmp_path_factory):
    from compaction.observers.history import read_history

    out = tmp_path_factory.mktemp("nitsche")
    histories = {}
    for variant in ("penalty", "symmetric", "skew"):
        summary = run(_scene(variant), out / variant)
        assert summary.complete, (variant, summary.failure)
        histories[variant] = read_history(out / variant / "history.h5")
    return histories


def test_nitsche_agrees_with_the_penalty_and_penetrates_far_less(hydrostatic_runs):
    """Default-path eighth cell, mesh 0.05, to D = 0.80. Sigma_m at D = 0.79 and 0.80:
    Nitsche within 1 % of the penalty (gamma0 = 1). Why 1 %: the penalty's own error at
    this stage is of that order, since its penetration (3e-5 R0) is ~1 % of the plate
    travel since first contact beyond the elastic range, and the contact advances one
    facet at a time on this mesh, which both methods resolve differently. Measured
    (symmetric): -0.25 % at 0.79, +0.37 % at 0.80; largest penetration 3.1e-7 against
    3.1e-5 R0 (100x). Penetration: at least 20x smaller."""
    pen = hydrostatic_runs["penalty"]
    for variant in ("symmetric", "skew"):
        h = hydrostatic_runs[variant]
        for D in (0.79, 0.80):
            ref = np.interp(D, pen["D"], pen["Sigma_m"])
            assert abs(np.interp(D, h["D"], h["Sigma_m"]) / ref - 1) < 0.01, (variant, D)
        assert h["max_penetration"].max() < pen["max_penetration"].max() / 20, variant


@pytest.mark.slow
@pytest.mark.parametrize("variant", ["symmetric"])
def test_prandtl_start_with_nitsche(variant, tmp_path):
    """tests/test_unit_cell.py's Prandtl check with Nitsche: small contacts
    (0.03 <= a/b <= 0.08) press at (2 + pi)/sqrt(3) = 2.97 within 5 % (window mean of
    p = F1 / a1_nodes, the width read off the surface nodes), on contact elements of
    0.00625 R0 (mesh.size 0.025, contact_ratio 0.25). Measured (run to D = 0.80): 2.970
    (symmetric), 2.962 (skew; add "skew" to the parameters to run it: 55-75 s more of
    CI's slow set, for a variant whose residual differs only in theta's sign).

    Why this mesh and this width. Near-exact contact needs the finer contact elements:
    at a/b = 0.03-0.08 the contact is 2-6 elements of the 0.05 mesh wide, and there any
    contact as stiff as Nitsche's presses high; by hand (2026-12-18, default material,
    hydrostatic to D = 0.80, mesh 0.05 with contact_ratio 0.25), p from the node width was
    3.33 with symmetric Nitsche, 3.27 with a penalty of gamma0 = 100 (penetration 1.6e-6 R0)
    and 3.10 with the default penalty (gamma0 = 1, 3.7e-5 R0, whose overlap widens the
    contact). On this mesh the penalty at gamma0 = 100 gives 2.969, the default one 2.911.
    The facet measure a1 (points under positive pressure) gives 3.19 (symmetric) and 3.22
    (skew) here, 8 % high: Nitsche's multiplier -R_-(sigma_nn + gamma g) is zero at some
    facet points inside the contact, where the surface has lifted by a small gap (by hand,
    to D = 0.792: counting also the points with g < 0 as touching gives 3.21, with
    g < 1e-7 R0 3.14), so a1 has holes; p = F / a1 is what the history's p1 column
    reports, and is not held here."""
    from compaction.observers.history import read_history

    scene = _scene(variant, D=0.792, mesh={"size": 0.025, "contact_ratio": 0.25})  # a/b = 0.08 near D = 0.789
    summary = run(scene, tmp_path)
    assert summary.complete, summary.failure
    h = read_history(tmp_path / "history.h5")
    ab = h["a1_nodes"] / h["b1"]
    window = (ab >= 0.03) & (ab <= 0.08)
    assert window.sum() >= 20, window.sum()
    p = np.mean(h["F1"][window] / h["a1_nodes"][window])
    assert abs(p / PRANDTL - 1) < 0.05, (variant, p)


# --------------------------------------------------------------------------- (d) Hertz


@pytest.mark.parametrize("theta, steps, step", [(1.0, 10, 0.0012), (0.0, 10, 0.0012),
                                               pytest.param(-1.0, 40, 0.0003, marks=pytest.mark.slow)])
def test_hertz_with_nitsche(theta, steps, step):
    """tests/test_hertz.py's checks with Nitsche (gamma0 = 100, GLL 7 points) on its
    elastic quarter disk: the half-width against the force within 3 %, the force against
    the indentation within 1 %. The skew variant needs steps 4x smaller (at 0.0012 its
    Newton diverges on the first contact, with either line search). Measured at the last
    load: a / a_Hertz - 1 = -0.61 % (symmetric at gamma0 = 10), -0.83 % (skew), P / P_Hertz
    - 1 = -0.38 %, -0.39 %."""
    from test_hertz import hertz_force, hertz_half_width, load_history

    rows = load_history(theta, gamma0=100.0, steps=steps, step=step, options={"snes_linesearch_type": "bt"})
    d, P, a = rows[-1]
    assert abs(a / hertz_half_width(P) - 1) < 0.03, (a, hertz_half_width(P))
    for d, P, a in rows:
        assert abs(P / hertz_force(d) - 1) < 0.01, (d, P, hertz_force(d))


# --------------------------------------------------------------------------- (e) probe


@pytest.mark.slow
def test_yield_surface_probe_with_nitsche(tmp_path):
    """The probe (unload, checkpoint, restore, reload; compaction/probe) with symmetric
    Nitsche: the facet stress has no state of its own, so restore needs nothing new.
    Hydrostatic precompact D = 0.80, mesh 0.05 (as tests/test_probe.py). Reloading along
    the loading direction (psi = 45) re-yields at the loading point within 1 % (the
    penalty's test and tolerance), and the psi = 0 point lies within 1 % of the
    penalty's. Measured: 45 deg -0.40261 against the loading point -0.40266 (0.01 %);
    0 deg (-0.1122, -0.4027) against the penalty's (-0.1101, -0.4014), 0.6 %. (At
    D = 0.85 on this mesh the three variants' points lie up to 1.5-2.2 % outside the
    penalty's and 1.0-1.6 % inside at the corner, psi = -15; on the default mesh 0.025
    the symmetric variant's are within 0.05 % at psi = -60, 0, 45: a contact-edge
    resolution effect. benchmarks/results/probe_contact_methods_D0.85_size*.md.)"""
    from compaction.probe import ProbeSettings, probe_yield_surface

    points = {}
    for variant in ("penalty", "symmetric"):
        result = probe_yield_surface(_scene(variant, D=0.80, mesh={"size": 0.05}), tmp_path / variant,
                                     ProbeSettings(angles=(0.0, 45.0)))
        assert result.failure is None, (variant, result.failure)
        by = {p.psi: p for p in result.probes}
        for psi in (0.0, 45.0):
            assert by[psi].status == "done", (variant, psi, by[psi].reason)
        points[variant] = {psi: np.array([by[psi].yield_point.Sigma1, by[psi].yield_point.Sigma2]) for psi in by}
        if variant == "symmetric":
            loaded = np.asarray(result.unloaded.Sigma_loaded)
    S45 = points["symmetric"][45.0]
    assert np.hypot(*(S45 - loaded)) <= 0.01 * np.hypot(*loaded), (S45, loaded)
    S0, P0 = points["symmetric"][0.0], points["penalty"][0.0]
    assert np.hypot(*(S0 - P0)) <= 0.01 * np.hypot(*P0), (S0, P0)
