"""General strain paths and hardening (Secs. 5 and 7, Figs. 14, 16, 19).

Closed-die (psi = 0) and hydrostatic (psi = 45 deg) compaction for N = 0 and N = 0.3 on
the default mesh, compared with each other as the paper does. The runs stop at D = 0.91,
just past the last window the tests read (0.90 + 0.004); to D = 0.95, as they did until
2026-12-22, they cost 20-23 % more for no assertion (measured, one core: the closed-die
N = 0 run 198.5 against 161.1 s; closed-die and hydrostatic N = 0.3 114.8 against 95.3 s).
(The hydrostatic N = 0 run is the default scene, shared with the other validation tests,
to D = 0.98.)
"""

import math

import numpy as np
import pytest

from fe_helpers import DEFAULT_TO_098

pytestmark = pytest.mark.slow

TARGET = 0.91


def _run(compacted, path, N):
    if path == "hydrostatic" and N == 0.0:
        return compacted(**DEFAULT_TO_098)  # the default scene, shared with test_validation_hydrostatic
    return compacted(path={"name": path, "target_density": TARGET}, material={"N": N})


def _at(h, key, D, half_width=0.004):
    """Window mean around D: the contact advances facet by facet, which saws F and a."""
    w = np.abs(h["D"] - D) <= half_width
    assert w.sum() >= 3
    return float(np.mean(h[key][w]))


@pytest.mark.parametrize("N", [0.0, 0.3])
def test_closed_die_needs_more_stress_than_hydrostatic(compacted, N):
    """Sec. 7 / Fig. 19: at equal D, -Sigma2 of closed-die exceeds that of hydrostatic."""
    cd, hy = _run(compacted, "closed-die", N), _run(compacted, "hydrostatic", N)
    for D in (0.82, 0.85, 0.88):
        assert -_at(cd, "Sigma2", D) > -_at(hy, "Sigma2", D), D


@pytest.mark.parametrize("D", [0.85, 0.90])
def test_total_contact_width_is_almost_path_independent(compacted, D):
    """Sec. 5.1 / Fig. 14a: 4 (a1 + a2) / (2 pi R0) nearly independent of the path; the
    issue asks for < 5 % between closed-die and hydrostatic at D = 0.85 and 0.90."""
    cd, hy = _run(compacted, "closed-die", 0.0), _run(compacted, "hydrostatic", 0.0)
    width = lambda h: 4 * (_at(h, "a1", D) + _at(h, "a2", D)) / (2 * math.pi)  # noqa: E731
    assert abs(width(cd) / width(hy) - 1) < 0.05, (width(cd), width(hy))


@pytest.mark.parametrize("path", ["hydrostatic", "closed-die"])
def test_stress_rises_with_hardening(compacted, path):
    """Sec. 7: compressibility falls as N rises: -Sigma2 at a given D is higher for N = 0.3."""
    soft, hard = _run(compacted, path, 0.0), _run(compacted, path, 0.3)
    for D in (0.82, 0.86, 0.89):
        assert -_at(hard, "Sigma2", D) > -_at(soft, "Sigma2", D), D


def test_closed_die_contacts_grow_anisotropically(compacted):
    """Sec. 6: under closed-die along x2, a2 grows faster than a1."""
    cd = _run(compacted, "closed-die", 0.0)
    for D in (0.80, 0.85, 0.89):
        assert _at(cd, "a2", D) > _at(cd, "a1", D), D
