"""Short runs of the unit cell: kinematics of Eq. 4, Prandtl's pressure, symmetry, Newton.

The runs stop at D = 0.80 (Stage I, a/b up to about 0.14) to stay within a minute each;
the long validation runs are in test_validation_hydrostatic.py (marked slow).
"""

import math

import numpy as np
import pytest

from compaction.scene import Scene, with_changes
from compaction.simulation import UnitCell, advance, run, step_control
from compaction.strain_path import compaction_path
from fe_helpers import ELASTIC_AREA_RATIO_BOUNDS, elastic_area_change_ratio, kink_cells, perturbation_off

PRANDTL = (2 + math.pi) / math.sqrt(3)  # Sec. 3.2


# The short runs use a mesh coarser than the default (they check mechanics, not converged
# values; the default mesh is validated in test_validation_*.py).
COARSE = {"size": 0.05, "contact_ratio": 0.25}


def _scene(**mesh):
    return with_changes(Scene(), path={"target_density": 0.80}, output={"progress": False}, mesh={**COARSE, **mesh})


@pytest.fixture(scope="module")
def eighth(tmp_path_factory):
    out = tmp_path_factory.mktemp("eighth")
    summary = run(_scene(), out)
    assert summary.complete, summary.failure
    return summary, out


def _history(out):
    from compaction.observers.history import read_history

    return read_history(out / "history.h5")


def test_run_reaches_target_exactly_and_writes_complete_files(eighth):
    summary, out = eighth
    h = _history(out)
    assert h["attrs"]["complete"]
    assert abs(h["D"][-1] - 0.80) < 1e-12  # the stepper lands on the target
    assert (out / "history.csv").exists() and not (out / "history.partial.h5").exists()
    csv = np.genfromtxt(out / "history.csv", delimiter=",", names=True)
    assert np.allclose(csv["Sigma_m"], h["Sigma_m"], rtol=1e-9)


def test_density_from_area_matches_eq4(eighth):
    """Plastic incompressibility: the measured D differs from Eq. 4 only by the elastic
    area change of the solid, D_area / D - 1 = c Sigma_m / (D K) with c in 0.87-1
    (fe_helpers.elastic_area_change_ratio). Measured to D = 0.80: c = 0.930-0.970 (and
    0.93-0.99 to D = 0.98 on meshes 0.05 and 0.025); |D_area / D - 1| <= 6e-5. The
    earlier bound, 2e-3, was 30 times the whole effect."""
    c = elastic_area_change_ratio(_history(eighth[1]), 1e4, 0.3)
    lo, hi = ELASTIC_AREA_RATIO_BOUNDS
    assert len(c) >= 5 and np.all((c >= lo) & (c <= hi)), c


def test_density_from_area_sees_a_wrong_bulk_modulus(tmp_path, monkeypatch):
    """The check above fails on a material whose elastic predictor has lambda 30 % low
    (K = 6600 instead of 8333 sigma_Y): measured c = 1.15-1.22."""
    from compaction.model.material import J2Material

    right = J2Material.lmbda
    monkeypatch.setattr(J2Material, "lmbda", property(lambda self: 0.7 * right.fget(self)))
    summary = run(_scene(), tmp_path)
    assert summary.complete, summary.failure
    c = elastic_area_change_ratio(_history(tmp_path), 1e4, 0.3)
    assert np.any(c > ELASTIC_AREA_RATIO_BOUNDS[1]), c


def test_small_contacts_press_at_prandtl(eighth):
    """For isolated contacts (a/b < 0.11, Sec. 3.2) the mean pressure is the flat-punch
    value 2.97 sigma_Y. p = F/a saws as the contact advances facet by facet, so the
    window mean over 0.03 <= a/b <= 0.08 is compared, to 5 % (the issue's tolerance)."""
    h = _history(eighth[1])
    ab = h["a1"] / h["b1"]
    window = (ab >= 0.03) & (ab <= 0.08)
    assert window.sum() >= 10
    p_mean = np.mean(h["p1"][window])
    assert abs(p_mean / PRANDTL - 1) < 0.05, p_mean


@pytest.mark.parametrize("N", [0.0, 0.3])
def test_newton_converges_quadratically_in_the_unit_cell(N):
    """Newton in the plastic regime of the unit cell (run to D = 0.86, contact zone fully
    plastic). For each converged increment the observed order
    q = log(r_k+1 / r_k) / log(r_k / r_k-1) of its last three residuals above the round-off
    floor (1e-8; atol is 1e-8) is computed; the median increment has q >= 1.8.

    The issue's log(r_k+1) / log(r_k) (with r normalised by r_0) depends on the residual's
    scale and reaches 2 only as r -> 0; measured here it has a median of 1.64 (N = 0) and
    1.85 (N = 0.3). About a third of the increments converge more slowly because quadrature
    points at the elastic-plastic boundary and at the contact edge still change state in the
    last iterations (the tangent itself is exact: see the Taylor test)."""
    results = []
    cell = UnitCell(with_changes(Scene(), material={"N": N}, path={"target_density": 0.86}, output={"progress": False}, mesh=COARSE))
    solve = cell.solver.solve

    def recording_solve():
        result = solve()
        results.append(result)
        return result

    cell.solver.solve = recording_solve
    advance(cell, *compaction_path(cell.scene), step_control(cell.scene))
    orders = []
    for result in results:
        r = np.array(result.residual_norms)
        r = r[r > 1e-8]
        if result.converged and len(r) >= 3:
            orders.append(np.log(r[-1] / r[-2]) / np.log(r[-2] / r[-3]))
    assert len(orders) >= 30
    assert np.median(orders) >= 1.8, np.percentile(orders, [25, 50, 75])


def test_field_output_only_when_asked_and_readable(tmp_path):
    """Fields at chosen densities: the XDMF/HDF5 pair exists only when asked for, has one
    step per requested D (times = D), and carries the arrays a ParaView user needs."""
    import h5py

    scene = with_changes(Scene(), path={"target_density": 0.79}, mesh=COARSE,
                         output={"progress": False, "fields": "densities", "densities": (0.788, 0.79)})
    summary = run(scene, tmp_path)
    assert summary.complete
    assert (tmp_path / "fields.xdmf").exists() and not (tmp_path / "fields.partial.xdmf").exists()
    text = (tmp_path / "fields.xdmf").read_text()
    for name in ("displacement", "contact_pressure", "cauchy_stress", "von_mises_stress", "equivalent_plastic_strain"):
        assert f'Name="{name}"' in text, name
    assert text.count("<Time ") == 2
    with h5py.File(tmp_path / "fields.h5") as h5:
        steps = sorted(k for k in h5 if k.startswith("Step"))
        assert len(steps) == 2
        eps_p = h5[steps[-1]]["CellData"]["equivalent_plastic_strain"][...]
        assert eps_p.max() > 1e-3 and eps_p.min() >= 0.0
    plain = run(with_changes(scene, output={"fields": "none"}), tmp_path / "plain")
    assert plain.complete and not (tmp_path / "plain" / "fields.xdmf").exists()


def _plastic_contact_state(N):
    """The eighth cell at D = 0.79 (mesh 0.05), then one more increment solved: a state
    with a plastic zone under an active penalty contact. Returns the cell."""
    cell = UnitCell(with_changes(Scene(), material={"N": N}, path={"target_density": 0.79}, output={"progress": False}, mesh=COARSE))
    path, t_end = compaction_path(cell.scene)
    advance(cell, path, t_end, step_control(cell.scene))
    cell.move_plates(path, t_end + 1e-5)
    assert cell.solver.solve().converged
    return cell


def taylor_remainders(cell, scale=1e-7, levels=14, corrupt_jacobian=None, residual=None):
    """|F(x + e d) - F(x) - e J d| for e = 2^-k, k < ``levels``, at the solved increment x
    (F the solver's residual, or ``residual(x, b)``).

    d: normal random, ``scale`` R0, zero on the Dirichlet dofs (eliminated) and on every
    cell near a kink (fe_helpers.kink_cells: yield or contact state within reach of the
    perturbation), so that second order holds over many levels; the cells it keeps are
    counted and must include plastic points and closed contact facets."""
    p, s = cell.problem, cell.solver
    x = p.du.x.petsc_vec.copy()
    F = residual or (lambda x, b: s._residual(None, x, b))
    b0 = s.b.duplicate()
    F(x, b0)
    s._jacobian(None, x, s.A, s.A)
    # margins: d moves a node by < 5 scale (normal samples), so a strain by < 5 scale / h
    # with h >= 0.006 and a stress by E 1e3 scale = 0.1 sigma_Y at scale 1e-7 for e = 1:
    # 1e5 scale is that 0.1 sigma_Y relative to the flow stress; the gap by < 5 scale
    near, kept = kink_cells(cell, yield_margin=1e5 * scale, gap_margin=10 * scale)
    assert kept["plastic_cells"] >= 100 and kept["closed_contact_facets"] >= 2, kept
    d = perturbation_off(p, near, x, scale)
    Jd = x.duplicate()
    s.A.mult(d, Jd)
    if corrupt_jacobian is not None:
        corrupt_jacobian(Jd)

    def remainder(e):
        xe = x.copy()
        xe.axpy(e, d)
        be = s.b.duplicate()
        F(xe, be)
        return np.linalg.norm(be.array - b0.array - e * Jd.array)

    return np.array([remainder(2.0**-k) for k in range(levels)])


def second_order_levels(r):
    """Longest run of consecutive halvings whose remainder ratio is 4 +- 10 %. The last
    levels reach the round-off floor (about 1e-9: the y = x sliding penalty, 1e3 E / h,
    times the round-off of x . m), where the ratios scatter around 1, so a run of 4s
    cannot come from there."""
    ratios = r[:-1] / r[1:]
    best = run_ = 0
    for ok in (ratios > 3.6) & (ratios < 4.4):
        run_ = run_ + 1 if ok else 0
        best = max(best, run_)
    return best


@pytest.mark.parametrize("N", [0.0, 0.3])
def test_tangent_is_consistent_taylor_test(N):
    """The Jacobian is the exact derivative of the residual at a plastic contact state:
    the Taylor remainder falls as e^2 (ratio 4 per halving, 3.6-4.4) over at least 4
    consecutive halvings above the round-off floor. Measured (scale 1e-7, 14 levels):
    ratios 4.00 over 6 consecutive levels for N = 0 and for N = 0.3, after 3-4 levels
    where e d still moves unmasked points across a kink, and before the round-off floor
    (8e-10) from the 11th on. The mask leaves 142 (N = 0) and 376 (N = 0.3) plastic cells
    of 492, and 4 closed contact facets, in the perturbation."""
    r = taylor_remainders(_plastic_contact_state(N))
    assert second_order_levels(r) >= 4, (r[:-1] / r[1:], r)


@pytest.mark.parametrize("N, mutation", [(0.0, "J(1 + 1e-3)"), (0.3, "H = 0")])
def test_taylor_test_fails_with_a_first_order_jacobian_error(N, mutation, monkeypatch):
    """The test above must fail on a Jacobian that is wrong by O(e): J d scaled by
    1 + 1e-3 (remainder ~ 1e-3 e |J d|), or for N = 0.3 the consistent tangent without the
    hardening slope (H* = 0, residual unchanged, tangent 1/(3 mu) instead of 1/(3 mu + H)).
    Measured: ratios 2.00 from the 4th (J scaled) or 5th (H = 0) level on; the longest
    run at 4 +- 10 % is 0 (N = 0) and 2 (both mutations at N = 0.3: 3.75, 3.80 and 3.66,
    4.28 in the first levels, where kinks are still crossed)."""
    cell = _plastic_contact_state(N)
    corrupt = None
    if mutation == "H = 0":
        from compaction.model.hardening import PowerLawHardening

        monkeypatch.setattr(PowerLawHardening, "_slope", lambda self, y: np.zeros_like(y))
    else:
        def corrupt(Jd):
            Jd.scale(1 + 1e-3)
    r = taylor_remainders(cell, corrupt_jacobian=corrupt)
    assert second_order_levels(r) < 4, (r[:-1] / r[1:], r)
