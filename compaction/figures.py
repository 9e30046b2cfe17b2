"""Plotting helpers shared by the figure demos (``demos/analytical_figures.py``,
``demos/fe_figures.py``): the analytical curves of Figs. 4 and 5 drawn onto a given
matplotlib axes, and small utilities.  Plain numpy + matplotlib (no FE imports); the
caller chooses the backend.
"""

from __future__ import annotations

import numpy as np

from compaction.analytical import geometry as geo
from compaction.analytical import slipline

D0 = geo.D0_SQUARE


def normalised_density(D):
    """(D - D0) / (1 - D0), the abscissa of Fig. 5(b)."""
    return (np.asarray(D, float) - D0) / (1.0 - D0)


def density_from_normalised(x):
    return D0 + np.asarray(x, float) * (1.0 - D0)


def plot_density_vs_contact(ax):
    """Fig. 4 analytical curves: D(a/b) from Eq. 12 (Stage I) and Eq. 14 (Stage II)."""
    r1 = np.linspace(0.0, slipline.interaction_limit_ratio(), 200)
    r2 = np.linspace(slipline.stage2_validity_ratio(), 1.0, 200)
    ax.plot(r1, geo.relative_density_hydrostatic_stage1(r1), "k-", label="Stage I, Eq. 12")
    ax.plot(r2, geo.relative_density_hydrostatic_stage2(r2), "k--", label="Stage II, Eq. 14")


_CURVES = {}


def pressure_curves():
    """(ra, ri, p_interaction, rs, p_stage2): the slip-line p/sigma_Y(a/b) branches of Fig. 5(a).

    Computed once per process.
    """
    if "p" not in _CURVES:
        rt = slipline.transition_ratio()
        rl = slipline.interaction_limit_ratio()
        r2 = slipline.stage2_validity_ratio()
        ra = np.linspace(1e-3, rt, 20)
        ri = np.linspace(rt, rl, 24)
        rs = np.linspace(r2, slipline.stage2_upper_ratio(), 20)
        # 48 net intervals: pressures to ~5e-5 sigma_Y, far below the line width
        pi_ = np.array([slipline.interaction_pressure(r, n=48) for r in ri])
        ps = np.array([slipline.stage2_field(r).pressure for r in rs])
        _CURVES["p"] = (ra, ri, pi_, rs, ps)
    return _CURVES["p"]


def plot_contact_pressure(ax, dotted_extension=True, prefix=""):
    """Fig. 5(a) slip-line curves: Prandtl, interaction field (Fig. 6b), Stage II (Fig. 6c)."""
    ra, ri, pi_, rs, ps = pressure_curves()
    P = slipline.prandtl_pressure()
    ax.plot(ra, np.full_like(ra, P), "k-", label=prefix + "Prandtl (isolated contact)")
    ax.plot(ri, pi_, "b-", label=prefix + "interaction field (Fig. 6b)")
    ax.plot(rs, ps, "r-", label=prefix + "Stage II field (Fig. 6c)")
    if dotted_extension:
        rdash = np.linspace(0.09, ri[0], 5)
        ax.plot(rdash, [slipline.interaction_pressure(r, n=48) for r in rdash], "b:", lw=1)


def plot_macroscopic_pressure(ax, normalised=True, prefix="", hexagonal=False):
    """Fig. 5(b) slip-line curves: -Sigma_m / sigma_Y = (a/b) p / sigma_Y (Eq. 15) versus
    (D - D0)/(1 - D0) (or D with ``normalised=False``).  With ``hexagonal`` (only on the
    normalised axis) the hexagonal array's curve of Sec. 3.3 is added
    (``compaction.analytical.hexagonal``)."""
    ra, ri, pi_, rs, ps = pressure_curves()
    P = slipline.prandtl_pressure()
    for r, p, style, lab in [(ra, np.full_like(ra, P), "k-", "Prandtl"),
                             (ri, pi_, "b-", "interaction"), (rs, ps, "r-", "Stage II")]:
        D = (geo.relative_density_hydrostatic_stage1(r) if style != "r-"
             else geo.relative_density_hydrostatic_stage2(r))
        ax.plot(normalised_density(D) if normalised else D, r * p, style, label=prefix + lab)
    if hexagonal and normalised:
        from compaction.analytical import hexagonal as hexa

        x, s = hexa.mean_stress_curve()
        ax.plot(x, s, "g--", label=prefix + "hexagonal array, Stage I")


def window_means(x, y, width):
    """Means of (x, y) over consecutive windows of ``width`` in x (x sorted or not).

    Returns (x_mean, y_mean) of the non-empty windows, in increasing x.  Used for the FE
    contact pressure p = F/a, which saws as the contact front advances facet by facet.
    """
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if x.size == 0:
        return x, y
    edges = np.arange(x.min(), x.max() + width, width)
    idx = np.clip(np.digitize(x, edges) - 1, 0, max(len(edges) - 1, 0))
    xm, ym = [], []
    for k in np.unique(idx):
        m = idx == k
        xm.append(x[m].mean())
        ym.append(y[m].mean())
    return np.array(xm), np.array(ym)
