"""The mesh-distortion measure (observers/quality.py) and the guard that stops a run."""

import numpy as np
import pytest

from compaction.compat import MPI, dolfinx
from compaction.observers.quality import MeshQuality, determinant_and_stretch


def _square(order):
    mesh = dolfinx.mesh.create_unit_square(MPI.COMM_WORLD, 3, 3)
    if order == 2:  # a P2 geometry like the unit cell's
        from compaction.mesh import unit_cell

        mesh = unit_cell(1.0, 0.3, 1.0, False, 2, MPI.COMM_WORLD).mesh
    return mesh


@pytest.mark.parametrize("order", [1, 2])
def test_affine_motions_give_their_stretch(order):
    """x -> Q diag(2, 0.5) x + c (a rotation Q after an isochoric stretch): det F = 1 and
    the stretch ratio is 4 at every point; a rigid motion gives 1 and 1."""
    mesh = _square(order)
    q = MeshQuality(mesh)
    assert q.measure() == pytest.approx((1.0, 1.0), abs=1e-12)
    c, s = np.cos(0.7), np.sin(0.7)
    A = np.array([[c, -s], [s, c]]) @ np.diag([2.0, 0.5])
    x = mesh.geometry.x
    x[:, :2] = x[:, :2] @ A.T + np.array([0.3, -1.0])
    det, stretch = q.measure()
    assert det == pytest.approx(1.0, abs=1e-12) and stretch == pytest.approx(4.0, rel=1e-12)


@pytest.mark.parametrize("dim", [2, 3])
def test_the_closed_form_is_the_singular_value_ratio(dim):
    """The 2D closed form (and the 3D SVD) against numpy's SVD of random, sheared,
    strongly stretched and folded matrices: 1e-10 relative (measured 3e-14)."""
    rng = np.random.default_rng(7)
    F = np.eye(dim) + 0.5 * rng.standard_normal((2000, dim, dim))
    F[0] = np.diag([30.0] + [1 / 30.0] * (dim - 1))  # stretch 900 (3D: 900 too)
    F[1] = np.eye(dim) + 5.0 * np.eye(dim, k=1)  # simple shear, det 1
    F[2] = -np.eye(dim)  # (2D: a rotation by pi; 3D: a reflection, det -1)
    det, stretch = determinant_and_stretch(F)
    s = np.linalg.svd(F, compute_uv=False)
    assert np.allclose(det, np.linalg.det(F), rtol=1e-10, atol=1e-12)
    ok = np.abs(det) > 1e-6  # the ratio of a nearly singular matrix is ill-conditioned
    assert np.allclose(stretch[ok], (s[:, 0] / s[:, -1])[ok], rtol=1e-10)
    assert stretch[0] == pytest.approx(900.0, rel=1e-12) and stretch[2] == pytest.approx(1.0, rel=1e-12)


def test_a_folded_cell_has_a_negative_determinant():
    mesh = _square(1)
    q = MeshQuality(mesh)
    mesh.geometry.x[:, 0] *= -1.0  # a reflection folds every cell
    assert q.measure()[0] == pytest.approx(-1.0)


def test_the_guard_stops_a_run_with_the_reason(tmp_path):
    """A limit below what the run reaches stops it after the increment that crossed it:
    history.failed.h5 with that row, and a message naming the field, D and what to try.
    (This coarse run reaches a stretch of 1.13 at D = 0.80.)"""
    from compaction.observers.history import read_history
    from compaction.scene import Scene, with_changes
    from compaction.simulation import run

    scene = with_changes(Scene(), path={"target_density": 0.80}, mesh={"size": 0.1, "contact_ratio": 0.25},
                         solver={"max_element_stretch": 1.1}, output={"progress": False})
    result = run(scene, tmp_path)
    assert not result.complete
    assert "solver.max_element_stretch = 1.1" in result.failure and "D = 0.7" in result.failure
    assert "target_density" in result.failure
    h = read_history(tmp_path / "history.failed.h5")
    assert h["max_stretch"][-1] > 1.1 and np.all(h["max_stretch"][:-1] <= 1.1)
