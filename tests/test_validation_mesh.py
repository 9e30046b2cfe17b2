"""Mesh convergence of the default mesh (hydrostatic, N = 0).

Three meshes, each the last halved in every size: one coarsening of the default (surface
size 0.05 R0), the default (0.025 R0, contact ratio 0.5) and one refinement (0.0125 R0).
Sigma_m at D = 0.90 changes by < 1 % from the default to the refinement (the issue's
tolerance), and the change per halving falls, for Sigma_m and for the contact half-width
at D = 0.86: the default sits in the converging range, not at a lucky crossing.
(benchmarks/README.md has the whole ladder.)

The refinement is not recomputed here: it is the committed reference of
benchmarks/accuracy_vs_time.py (benchmarks/results/reference/hydrostatic-N0/: the 0.0125
mesh to D = 0.95 with increments <= 2.5e-4 and Newton to 1e-9 sigma_Y R0, 2217 s of one
core), which `accuracy_vs_time.py --cases hydrostatic-N0` remakes when its scene changes.
Recomputing the 0.0125 mesh at the default increments made this the longest test of the
suite (1359 s of one worker in a `.ci/run` of b1830c2 on 2026-12-22, whose serial leg
took 2799 s on two). The rung is now finer in the increments too, so much the better for
a convergence check; its scene is checked to be the default's with the mesh halved.
"""

import tomllib
from dataclasses import fields, replace
from pathlib import Path

import numpy as np
import pytest

from fe_helpers import DEFAULT_TO_098
from compaction.observers.history import read_history
from compaction.scene import MeshSpec, Scene, scene_from_dict

pytestmark = pytest.mark.slow

DEFAULT = MeshSpec()
REFERENCE = Path(__file__).resolve().parents[1] / "benchmarks/results/reference/hydrostatic-N0/history.h5"


def _window(h, key, D, half_width=0.003):
    w = np.abs(h["D"] - D) <= half_width
    values = h["a1"] / h["b1"] if key == "ab" else h[key]
    return float(np.mean(values[w]))


@pytest.fixture(scope="module")
def finer():
    """The refinement (0.0125 R0): the committed reference, after checking that it is the
    default scene with the mesh halved (material, path, contact and the rest of the mesh
    as the default's), so that a changed default cannot be compared with a stale rung."""
    h = read_history(REFERENCE)
    ref, default = scene_from_dict(tomllib.loads(str(h["attrs"]["scene"]))), Scene()
    # every section as the default's, but for the mesh size (halved), how far it runs,
    # and the solver's increments and tolerance (finer: that is what makes it a reference)
    expected = replace(default, name=ref.name, solver=ref.solver, output=ref.output,
                       mesh=replace(default.mesh, size=default.mesh.size / 2),
                       path=replace(default.path, target_density=ref.path.target_density))
    differ = [f.name for f in fields(Scene) if getattr(ref, f.name) != getattr(expected, f.name)]
    assert not differ, f"the reference's {differ} differ from the default scene's: remake it (module docstring)"
    assert ref.path.target_density >= 0.905 and bool(h["attrs"]["complete"]), ref.path
    return h


def _coarser(compacted):
    return compacted(mesh={"size": DEFAULT.size * 2, "contact_ratio": DEFAULT.contact_ratio},
                     path={"target_density": 0.905})


def test_sigma_m_converged_to_one_percent_at_the_default_mesh(compacted, finer):
    """Measured: -1.0012 (default) against -1.0051 (refinement), 0.39 % apart."""
    default = compacted(**DEFAULT_TO_098)  # shared with the other validation tests
    s0, s1 = _window(default, "Sigma_m", 0.90), _window(finer, "Sigma_m", 0.90)
    assert abs(s0 / s1 - 1) < 0.01, (s0, s1)


@pytest.mark.parametrize("key, D", [("Sigma_m", 0.90), ("ab", 0.86)])
def test_the_change_per_halving_falls(compacted, finer, key, D):
    """Measured, coarse / default / refinement: Sigma_m(0.90) -1.0067 / -1.0012 / -1.0051
    (changes 5.5e-3 then 3.9e-3); a/b(0.86) 0.3271 / 0.3382 / 0.3443 (1.1e-2 then 6.1e-3)."""
    coarse, default = _coarser(compacted), compacted(**DEFAULT_TO_098)
    c, d, f = (_window(h, key, D) for h in (coarse, default, finer))
    assert abs(f - d) < abs(d - c), (c, d, f)


def _sawtooth(h, key):
    """Relative scatter of p = F1 / a (a = h[key]) about a cubic in D over 0.82 < D < 0.90:
    the sawtooth the contact edge leaves as it crosses the surface points."""
    w = (h["D"] > 0.82) & (h["D"] < 0.90)
    D, p = h["D"][w], h["F1"][w] / h[key][w]
    return float(np.std(p - np.polyval(np.polyfit(D, p, 3), D)) / np.mean(p))


def test_contact_width_from_the_facet_points_is_the_finer_measure(compacted, finer):
    """Which half-width p = F / a uses (issue 9): ``a1`` (surface length under positive
    pressure, resolved by the facet quadrature points) or ``a1_nodes`` (from the node gaps,
    as the paper reads it, Sec. 3.1). On the three meshes p's sawtooth with a1 is about half
    that with a1_nodes and halves per mesh halving, and the two measures converge to each
    other at first order in h. Measured (sizes 0.05, 0.025, 0.0125; the last the reference,
    whose smaller increments sample the sawtooth 7x as densely): sawtooth 4.40, 1.92,
    1.01 % with a1 against 9.9, 4.2, 2.0 % with a1_nodes; mean |a1 - a1_nodes| / b0 =
    0.0146, 0.0062, 0.0032. (The 0.0125 mesh at the default increments, the rung this
    test computed before, gave 0.95 %, 1.9 % and 0.0029.)"""
    ladder = (_coarser(compacted), compacted(**DEFAULT_TO_098), finer)
    facet = [_sawtooth(h, "a1") for h in ladder]
    nodes = [_sawtooth(h, "a1_nodes") for h in ladder]
    apart = [float(np.mean(np.abs(h["a1"] - h["a1_nodes"])[(h["D"] > 0.82) & (h["D"] < 0.90)] / h["b2"][0]))
             for h in ladder]
    assert all(f < 0.6 * n for f, n in zip(facet, nodes)), (facet, nodes)
    assert facet[0] > 1.6 * facet[1] > 1.6 ** 2 * facet[2], facet
    assert apart[0] > 1.6 * apart[1] > 1.6 ** 2 * apart[2], apart
