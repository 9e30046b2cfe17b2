"""Regenerate the finite-element figures of Sridhar, Fleck & Akisanya (2000) from runs of
this code, with the analytical curves beside them.

Figures (one PNG each, in ``--out``):

- fig02_fe: the mesh of the quarter and eighth cells with the boundary conditions;
- fig04_fe: D versus a/b on the hydrostatic path, FE a1/b1 against Eqs. 12 and 14;
- fig05a_fe: p/sigma_Y versus a/b, FE p1 (window means, raw points faint) against the
  slip-line curves (Prandtl, interaction field, Stage II);
- fig05b_fe: -Sigma_m/sigma_Y versus (D - D0)/(1 - D0), FE against Eq. 15;
- fig14a, fig14b: total contact width 4(a1 + a2)/(2 pi R0) and -Sigma_m/sigma_Y versus D
  for the strain paths psi = 0, 15, 30, 45, 60 deg (psi = 90 is the mirror of psi = 0);
- fig15a, fig15b: p1/sigma_Y and p2/sigma_Y versus E2 for those paths;
- fig16a, fig16b: -Sigma1/sigma_Y and -Sigma2/sigma_Y versus E2;
- fig19: -Sigma2/sigma_Y versus D for N = 0, 0.1, 0.2, 0.3, hydrostatic and closed-die.

The runs go through ``compaction.sweep.run_sweep`` into ``--runs`` (two sweeps: ``paths``
over path.psi at N = 0, and ``hardening`` over material.N > 0 x path.psi = 45, 0; the
N = 0 curves of Fig. 19 are the psi = 45 and 0 runs of ``paths``), so running the same
command again resumes and reuses every completed run. A case that fails is reported and
its figures are drawn without it (exit code 1).

    python demos/fe_figures.py [--runs out/fe_runs] [--out out/figures]
                               [--target-density 0.95] [--mesh-size H] [--quick]

``--quick``: target D = 0.80, mesh size 0.05, psi = 0 and 45 only, N = 0 and 0.3 (for tests).
"""

from __future__ import annotations

import argparse
import math
import pathlib
import sys
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from compaction import figures as figs  # noqa: E402
from compaction.analytical import geometry as geo  # noqa: E402
from compaction.analytical import slipline  # noqa: E402
from compaction.observers.history import read_history  # noqa: E402
from compaction.scene import Scene, with_changes  # noqa: E402

PSI_ALL = (45.0, 0.0, 15.0, 30.0, 60.0)  # hydrostatic first: Figs. 4 and 5 need it
N_ALL = (0.0, 0.1, 0.2, 0.3)
PSI_QUICK = (45.0, 0.0)
N_QUICK = (0.0, 0.3)
DPI = 110


# --------------------------------------------------------------------------- runs


def base_scene(target_density: float, mesh_size: float | None) -> Scene:
    mesh = {} if mesh_size is None else {"size": float(mesh_size)}
    return with_changes(Scene(), path={"name": "", "psi": 45.0, "target_density": float(target_density)},
                        mesh=mesh, output={"progress": False})


def sweeps(base: Scene, psis, Ns) -> list[tuple[str, Scene, dict]]:
    out = [("paths", base, {"path.psi": list(psis)})]
    hard = [N for N in Ns if N != 0.0]
    if hard:
        out.append(("hardening", base, {"material.N": hard, "path.psi": [45.0, 0.0]}))
    return out


def run_all(runs: pathlib.Path, base: Scene, psis, Ns, runner=None):
    """Run (or resume) the sweeps; return ({(N, psi): history}, [failure lines])."""
    from compaction.sweep import run_sweep

    results, failures = {}, []
    for name, scene, axes in sweeps(base, psis, Ns):
        records = run_sweep(scene, axes, runs / name, runner=runner)
        for r in records:
            values = dict(r.case.values)
            key = (float(values.get("material.N", scene.material.N)), float(values["path.psi"]))
            if r.ok:
                results[key] = read_history(runs / name / r.case.name / "history.h5")
            else:
                failures.append(f"{name}/{r.case.name}: {r.status}: {r.reason}")
    return results, failures


# --------------------------------------------------------------------------- helpers


def _finite(*arrays):
    m = np.ones_like(np.asarray(arrays[0], float), dtype=bool)
    for a in arrays:
        m &= np.isfinite(np.asarray(a, float))
    return m


def _psi_colors(psis):
    cmap = plt.get_cmap("viridis")
    order = sorted(psis)
    return {p: cmap(0.9 * k / max(1, len(order) - 1)) for k, p in enumerate(order)}


def _missing(ax, text):
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", color="r", fontsize=9)


def _save(fig, out, name):
    fig.tight_layout()
    fig.savefig(out / name, dpi=DPI)
    plt.close(fig)
    return out / name


def _smoothed(x, y, n_windows=40):
    """Window means of y over n_windows equal windows of x (for the sawing p = F/a)."""
    m = _finite(x, y)
    if m.sum() < 2:
        return np.asarray(x)[m], np.asarray(y)[m]
    x, y = np.asarray(x)[m], np.asarray(y)[m]
    span = x.max() - x.min()
    return figs.window_means(x, y, span / n_windows if span > 0 else 1.0)


# --------------------------------------------------------------------------- figures


def fig04(out, h, label):
    fig, ax = plt.subplots(figsize=(5, 4))
    figs.plot_density_vs_contact(ax)
    if h is not None:
        r = h["a1"] / h["b1"]
        m = _finite(r) & (h["a1"] > 0)
        ax.plot(r[m], h["D"][m], "o", ms=2.5, color="tab:orange", label=f"F.E. $a_1/b_1$ ({label})")
    else:
        _missing(ax, "hydrostatic FE run failed")
    ax.set_xlabel("$a/b$")
    ax.set_ylabel("relative density $D$")
    ax.set_xlim(0, 1)
    ax.set_ylim(geo.D0_SQUARE - 0.01, 1.0)
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title("Fig. 4: hydrostatic compaction, D vs contact size")
    return _save(fig, out, "fig04_fe_density_vs_contact.png")


def fig05a(out, h, label, sigma_Y, window):
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    figs.plot_contact_pressure(ax, prefix="s.l.f. ")
    if h is not None:
        r = h["a1"] / h["b1"]
        p = h["p1"] / sigma_Y
        m = _finite(r, p) & (h["a1"] > 0)
        ax.plot(r[m], p[m], ".", ms=2, color="0.6", alpha=0.35, label="F.E. $p_1$, every increment")
        rm, pm = figs.window_means(r[m], p[m], window)
        ax.plot(rm, pm, "o-", ms=3, color="tab:orange", lw=1.2,
                label=f"F.E. $p_1$, means over $\\Delta(a/b)$ = {window:g} ({label})")
    else:
        _missing(ax, "hydrostatic FE run failed")
    ax.set_xlabel("$a/b$")
    ax.set_ylabel(r"$p/\sigma_Y$")
    ax.set_xlim(0, 1)
    ax.set_ylim(1.5, 4.0)
    ax.legend(fontsize=7, loc="upper right")
    ax.set_title("Fig. 5(a): mean contact pressure, hydrostatic")
    return _save(fig, out, "fig05a_fe_contact_pressure.png")


def fig05b(out, h, label, sigma_Y):
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    figs.plot_macroscopic_pressure(ax, prefix="s.l.f. ", hexagonal=True)
    if h is not None:
        ax.plot(figs.normalised_density(h["D"]), -h["Sigma_m"] / sigma_Y, "-", color="tab:orange",
                lw=1.5, label=f"F.E. ({label})")
    else:
        _missing(ax, "hydrostatic FE run failed")
    ax.set_xlabel(r"$(D - D_0)/(1 - D_0)$,  $D_0 = \pi/4$")
    ax.set_ylabel(r"$-\Sigma_m/\sigma_Y$")
    ax.set_xlim(0, 1)
    ax.set_ylim(bottom=0)
    top = ax.secondary_xaxis("top", functions=(figs.density_from_normalised, figs.normalised_density))
    top.set_xlabel("$D$", fontsize=8)
    top.tick_params(labelsize=7)
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title("Fig. 5(b): macroscopic pressure, hydrostatic (square array)", fontsize=10)
    return _save(fig, out, "fig05b_fe_macroscopic_pressure.png")


def _stage1_contact_width(psi, D_max, R0=1.0, n=80):
    """Total contact width 4(a1 + a2)/(2 pi R0) along the path from the Stage I geometry
    (Eqs. 7-9: free surface an arc of radius R), up to D_max or until the flats meet."""
    Ds, ws = [], []
    t = math.radians(psi)
    for D in np.linspace(geo.D0_SQUARE + 1e-4, D_max, n):
        lam = math.log(D / geo.D0_SQUARE) / (math.sin(t) + math.cos(t))
        try:
            g = geo.stage1_geometry(-lam * math.sin(t), -lam * math.cos(t), R0)
        except ValueError:
            break
        if math.atan2(g.a1, g.b1) + math.atan2(g.a2, g.b2) > 0.5 * math.pi:
            break
        Ds.append(D)
        ws.append(geo.total_contact_width(g) * R0 / R0)
    return np.array(Ds), np.array(ws)


def fig14(out, paths, R0, sigma_Y, D_target):
    colors = _psi_colors(paths)
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    for psi in sorted(paths):
        h = paths[psi]
        D, w = _stage1_contact_width(psi, D_target, R0)
        ax.plot(D, w, ":", color=colors[psi], lw=1)
        if h is not None:
            ax.plot(h["D"], 4 * (h["a1"] + h["a2"]) / (2 * math.pi * R0), "-", color=colors[psi],
                    label=f"F.E. $\\psi$ = {psi:g}°")
    ax.plot([], [], "k:", lw=1, label="Stage I geometry (Eqs. 7-9)")
    ax.set_xlabel("relative density $D$")
    ax.set_ylabel(r"$4(a_1 + a_2)/(2\pi R_0)$")
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title("Fig. 14(a): total contact width, proportional strain paths", fontsize=10)
    f1 = _save(fig, out, "fig14a_fe_contact_width.png")

    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    figs.plot_macroscopic_pressure(ax, normalised=False, prefix="s.l.f. hydrostatic, ")
    for line in ax.get_lines():
        line.set_alpha(0.5)
        line.set_lw(1)
    for psi in sorted(paths):
        h = paths[psi]
        if h is not None:
            ax.plot(h["D"], -h["Sigma_m"] / sigma_Y, "-", color=colors[psi], lw=1.5,
                    label=f"F.E. $\\psi$ = {psi:g}°")
    ax.set_xlabel("relative density $D$")
    ax.set_ylabel(r"$-\Sigma_m/\sigma_Y$")
    ax.set_xlim(geo.D0_SQUARE, D_target + 0.005)
    _top_ylim(ax, paths, lambda h: -h["Sigma_m"] / sigma_Y)
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title(r"Fig. 14(b): mean macroscopic stress $\Sigma_m$, strain paths", fontsize=10)
    return [f1, _save(fig, out, "fig14b_fe_mean_stress.png")]


def _top_ylim(ax, runs, f):
    vals = [np.nanmax(f(h)) for h in runs.values() if h is not None and np.isfinite(f(h)).any()]
    if vals:
        ax.set_ylim(0, 1.15 * max(vals))


def fig15_16(out, paths, sigma_Y):
    colors = _psi_colors(paths)
    written = []
    specs = [
        ("fig15a_fe_p1.png", "p1", 1, r"$p_1/\sigma_Y$", "Fig. 15(a): contact pressure $p_1$", True),
        ("fig15b_fe_p2.png", "p2", 1, r"$p_2/\sigma_Y$", "Fig. 15(b): contact pressure $p_2$", True),
        ("fig16a_fe_sigma1.png", "Sigma1", -1, r"$-\Sigma_1/\sigma_Y$", r"Fig. 16(a): macroscopic stress $\Sigma_1$", False),
        ("fig16b_fe_sigma2.png", "Sigma2", -1, r"$-\Sigma_2/\sigma_Y$", r"Fig. 16(b): macroscopic stress $\Sigma_2$", False),
    ]
    for name, col, sign, ylabel, title, pressure in specs:
        fig, ax = plt.subplots(figsize=(5.5, 4.2))
        top = []
        for psi in sorted(paths):
            h = paths[psi]
            if h is None:
                continue
            x, y = -h["E2"], sign * h[col] / sigma_Y
            a = h["a1" if col.endswith("1") else "a2"]
            m = _finite(x, y) & ((a > 0) if pressure else True)
            if pressure:
                ax.plot(x[m], y[m], "-", color=colors[psi], lw=0.6, alpha=0.3)
                xm, ym = _smoothed(x[m], y[m])
                ax.plot(xm, ym, "-", color=colors[psi], lw=1.5, label=f"$\\psi$ = {psi:g}°")
                if ym.size:
                    top.append(np.nanmax(ym))
            else:
                ax.plot(x[m], y[m], "-", color=colors[psi], lw=1.5, label=f"$\\psi$ = {psi:g}°")
                if m.any():
                    top.append(np.nanmax(y[m]))
        if pressure:
            ax.axhline(slipline.prandtl_pressure(), color="k", ls=":", lw=1,
                       label=r"Prandtl, $(2 + \pi)/\sqrt{3}$")
            ax.plot([], [], "-", color="0.5", lw=0.6, alpha=0.5, label="every increment (faint)")
            ax.set_ylim(1.5, max(4.0, 1.05 * max(top, default=0)))
        else:
            ax.set_ylim(0, 1.1 * max(top, default=1.0))
        if not top:
            _missing(ax, "no completed FE run")
        ax.set_xlim(left=0)
        ax.set_xlabel("$-E_2$ (true strain)")
        ax.set_ylabel(ylabel)
        ax.legend(fontsize=8, loc="upper left" if not pressure else "upper right")
        ax.set_title(f"{title} vs $E_2$, strain paths", fontsize=10)
        written.append(_save(fig, out, name))
    return written


def fig19(out, results, Ns, sigma_Y):
    cmap = plt.get_cmap("plasma")
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    top = []
    for k, N in enumerate(sorted(Ns)):
        c = cmap(0.85 * k / max(1, len(Ns) - 1))
        for psi, ls, what in ((45.0, "-", "hydrostatic"), (0.0, "--", "closed-die")):
            h = results.get((N, psi))
            if h is None:
                continue
            y = -h["Sigma2"] / sigma_Y
            ax.plot(h["D"], y, ls, color=c, lw=1.5, label=f"$N$ = {N:g}, {what}")
            top.append(np.nanmax(y))
    if not top:
        _missing(ax, "no completed FE run")
    ax.set_xlabel("relative density $D$")
    ax.set_ylabel(r"$-\Sigma_2/\sigma_Y$")
    ax.set_ylim(0, 1.1 * max(top, default=1.0))
    ax.legend(fontsize=7, loc="upper left", ncol=2)
    ax.set_title("Fig. 19: strain hardening, hydrostatic and closed-die", fontsize=10)
    return _save(fig, out, "fig19_fe_hardening.png")


def fig02(out, base):
    """Fig. 2: the mesh of the quarter cell (and the eighth cell used on the hydrostatic
    path) with its boundary conditions: rollers on the symmetry lines, the rigid
    frictionless plates at b1 = R0 exp(E1), b2 = R0 exp(E2), the free surface."""
    from matplotlib.collections import PolyCollection

    from compaction.compat import MPI, geometry_dofmap
    from compaction.mesh import unit_cell

    g = base.mesh
    fig, axs = plt.subplots(1, 2, figsize=(10, 5))
    for ax, eighth in zip(axs, (False, True)):
        cell = unit_cell(g.radius, g.size, g.contact_ratio, eighth, g.order, MPI.COMM_SELF)
        x = cell.mesh.geometry.x[:, :2]
        tri = geometry_dofmap(cell.mesh)[:, :3]  # the vertices of the (curved) triangles
        ax.add_collection(PolyCollection(x[tri], facecolor="none", edgecolor="0.3", lw=0.3))
        R = g.radius
        ax.plot([R, R], [0, 0.45 * R], color="C3", lw=3, label="rigid plate (frictionless)")
        if not eighth:
            ax.plot([0, 0.45 * R], [R, R], color="C3", lw=3)
            ax.plot(np.zeros(9), np.linspace(0.05, 0.95, 9) * R, ">", color="C0", ms=5,
                    label="symmetry: roller")
        else:
            t = np.linspace(0.05, 0.65, 7) * R
            ax.plot(t, t, "o", color="C2", ms=4, mfc="none", label="symmetry y = x: sliding")
        ax.plot(np.linspace(0.05, 0.95, 9) * R, np.zeros(9), "^", color="C0", ms=5,
                label=None if not eighth else "symmetry: roller")
        n = cell.mesh.topology.index_map(2).size_global
        ax.set_title(f"{'eighth' if eighth else 'quarter'} cell: {n} P{g.order} triangles, "
                     f"surface size {g.size:g} R0", fontsize=9)
        ax.set_aspect("equal")
        ax.set_xlim(-0.08 * R, 1.08 * R)
        ax.set_ylim(-0.08 * R, 1.08 * R)
        ax.legend(fontsize=7, loc="upper right")
    fig.suptitle("Fig. 2: finite element mesh of the unit cell and its boundary conditions", fontsize=10)
    return _save(fig, out, "fig02_fe_mesh.png")


def draw_all(out, results, base, psis, Ns, window):
    sigma_Y, R0 = base.material.sigma_Y, base.mesh.radius
    D_target = base.path.target_density
    paths = {psi: results.get((0.0, psi)) for psi in psis}
    hyd = paths.get(45.0)
    label = f"h = {base.mesh.size:g} $R_0$"
    written = [fig02(out, base), fig04(out, hyd, label), fig05a(out, hyd, label, sigma_Y, window), fig05b(out, hyd, label, sigma_Y)]
    written += fig14(out, paths, R0, sigma_Y, D_target)
    written += fig15_16(out, paths, sigma_Y)
    written.append(fig19(out, results, Ns, sigma_Y))
    return written


def main(argv=None, runner=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", default="out/fe_runs", help="directory of the sweeps (resumed when re-run)")
    ap.add_argument("--out", default="out/figures", help="output directory for the PNGs")
    ap.add_argument("--target-density", type=float, default=None, help="final D of every run (default 0.95)")
    ap.add_argument("--mesh-size", type=float, default=None, help="mesh.size / R0 (default: the scene default)")
    ap.add_argument("--window", type=float, default=0.025,
                    help="width in a/b of the windows over which FE p1 is averaged in Fig. 5(a)")
    ap.add_argument("--quick", action="store_true",
                    help="tiny: D = 0.80, mesh size 0.05, psi = 0 and 45, N = 0 and 0.3")
    args = ap.parse_args(argv)
    if args.quick:
        D = 0.80 if args.target_density is None else args.target_density
        h = 0.05 if args.mesh_size is None else args.mesh_size
        psis, Ns = PSI_QUICK, N_QUICK
    else:
        D = 0.95 if args.target_density is None else args.target_density
        h = args.mesh_size
        psis, Ns = PSI_ALL, N_ALL
    base = base_scene(D, h)
    runs, out = pathlib.Path(args.runs), pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    results, failures = run_all(runs, base, psis, Ns, runner=runner)
    from compaction.compat import MPI

    if MPI.COMM_WORLD.rank != 0:  # under mpiexec the runs are parallel, the drawing is rank 0's
        return 1 if failures else 0
    written = draw_all(out, results, base, psis, Ns, args.window)
    print(f"fe_figures: {len(written)} figures in {out} (runs in {runs}, {time.perf_counter() - t0:.1f} s)")
    if failures:
        print(f"fe_figures: {len(failures)} case(s) did not complete; their figures are drawn without them:")
        for line in failures:
            print("    " + line)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
