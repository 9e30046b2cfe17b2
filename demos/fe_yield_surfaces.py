"""FE yield surfaces of precompacts by probing (Secs. 4.3, 4.5, 6; Figs. 9, 13, 17, 18).

Each precompact (hydrostatic D = 0.80, 0.85 for Fig. 9; closed-die D = 0.80, 0.85 for
Fig. 17(a); with ``--stage2`` also D = 0.95 and 0.98 for Figs. 13, 17(b) and 18) is compacted,
unloaded and probed along the default strain paths by ``compaction.probe.probe_yield_surface``,
as ``compaction probe`` does: a hydrostatic precompact on the eighth cell, probed on the quarter
cell made of it and its mirror image, each probe at psi and 90 - psi run once (9 of the 17
default angles); a closed-die one on the quarter cell. The FE points are drawn with the
slip-line surfaces of ``compaction.analytical.yield_surfaces`` (Stage I: mechanisms A-F on
the Sec. 2.2 geometry; Stage II: Fig. 12 fields) and, for Figs. 13 and 17(b), Gurson's
Eq. 31; the numbers the figures show, for the cases of the invocation, go into
``yield_surfaces.md`` beside them (``summary``).

    python demos/fe_yield_surfaces.py [--runs out/fe_probe] [--out docs/img/fe]
                                      [--mesh-size H] [--stage2] [--quick]

A case whose ``yield_surface.h5`` is complete for exactly its scene and settings is
reused, so running again only redraws. ``--quick``: mesh size 0.05, fewer angles.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from compaction.probe import (  # noqa: E402
    ProbeSettings,
    probe_scene,
    probe_yield_surface,
    radius_ratio,
    read_yield_surface,
    surface_polyline,
    vertex_at,
)
from compaction.scene import Scene, scene_to_toml, with_changes  # noqa: E402

QUICK_ANGLES = (-60.0, -15.0, 0.0, 15.0, 30.0, 45.0, 60.0, 75.0, 90.0, 105.0, 150.0)
DPI = 110


def case_scene(path: str, D: float, mesh_size: float | None) -> Scene:
    changes = {"path": {"name": path, "psi": None, "target_density": D, "target_E2": None},
               "output": {"progress": False}}
    if mesh_size is not None:
        changes["mesh"] = {"size": mesh_size}
    scene = with_changes(Scene(name=f"{path} D = {D}"), **changes)
    probe_scene(scene)  # the square array only; the procedure picks the cell, as the CLI's does
    return scene


def say(msg: str) -> None:
    """Print on rank 0 only (the probes run on every rank under mpiexec)."""
    from compaction.compat import MPI

    if MPI.COMM_WORLD.rank == 0:
        print(msg, flush=True)


def run_case(scene: Scene, settings: ProbeSettings, out: pathlib.Path) -> dict:
    from dataclasses import asdict

    from compaction.probe.procedure import on_eighth_cell

    done = out / "yield_surface.h5"
    if done.exists():
        data = read_yield_surface(done)
        # the file stores the probes' (quarter-cell) scene; the cell of the precompaction
        # is the precompact group's "cell" (files from before 2026-12-22 lack it: rerun)
        cell = "eighth" if on_eighth_cell(scene) else "quarter"
        if data["attrs"].get("scene") == scene_to_toml(probe_scene(scene)) and \
                data.get("precompact", {}).get("attrs", {}).get("cell") == cell and \
                json.loads(data["attrs"]["settings"]) == json.loads(json.dumps(asdict(settings))):
            say(f"  reusing {done}")
            return data
    t0 = time.perf_counter()
    result = probe_yield_surface(scene, out, settings, log=lambda m: say("  " + m))
    say(f"  {scene.name}: {time.perf_counter() - t0:.1f} s -> {result.path}")
    return read_yield_surface(result.path)


def closed_surface(table) -> np.ndarray:
    """The FE points as a curve from the Sigma1 axis to the Sigma2 axis."""
    return surface_polyline(table["Sigma1"], table["Sigma2"])


def draw(ax, data, label: str, color: str):
    t = data["yield_points"]
    ok = t["done"] > 0
    P = closed_surface({k: t[k][ok] for k in ("Sigma1", "Sigma2")})
    ax.plot(-P[:, 0], -P[:, 1], "o-", color=color, ms=4, lw=1.5, label=f"FE {label}")
    SL = data["unload"]["Sigma_loaded"]
    ax.plot(-SL[0], -SL[1], "*", color=color, ms=13, mec="k", label=f"loading point {label}")
    v = vertex_at(SL, t["psi"][ok], t["Sigma1"][ok], t["Sigma2"][ok])
    return v


def analytical_stage1(ax, D, path, color):
    from compaction.analytical.yield_surfaces import precompact_geometry, slipline_yield_surface_stage1

    try:
        s = slipline_yield_surface_stage1(precompact_geometry(D, path))
    except ValueError as err:  # pragma: no cover - outside the analytical model's range
        print(f"  no slip-line surface for {path} D = {D}: {err}")
        return
    ax.plot(-s.sigma1, -s.sigma2, "--", color=color, lw=1, label=f"slip-line D = {D}")


def figure(cases, title, fname, out, stage2=False, gurson_only=False):
    fig, ax = plt.subplots(figsize=(5.6, 5.2))
    colors = ["C0", "C3", "C2", "C1"]
    notes = []
    for (path, D, data), c in zip(cases, colors):
        v = draw(ax, data, f"D = {D}", c)
        notes.append(f"D = {D}: normal cone at loading point psi = {v.cone}, chord angle {v.angle:.0f} deg")
        if stage2:
            from compaction.analytical.gurson import gurson_yield_surface
            from compaction.analytical.yield_surfaces import slipline_yield_surface_stage2

            if not gurson_only:  # the Fig. 12 fields are for hydrostatic precompacts only
                s = slipline_yield_surface_stage2(D)
                ax.plot(-s.sigma1, -s.sigma2, "--", color=c, lw=1, label=f"slip-line D = {D}")
            g1, g2 = gurson_yield_surface(D)
            m = (g1 <= 0) & (g2 <= 0)
            # NaN outside the compressive quadrant: no chord drawn across the gap
            ax.plot(-np.where(m, g1, np.nan), -np.where(m, g2, np.nan), ":", color=c, lw=1,
                    label=f"Gurson D = {D}")
        else:
            analytical_stage1(ax, D, path, c)
    ax.set_xlabel(r"$-\Sigma_1/\sigma_Y$")
    ax.set_ylabel(r"$-\Sigma_2/\sigma_Y$")
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / fname, dpi=DPI)
    plt.close(fig)
    print(f"{fname}: " + "; ".join(notes))


def summary(data: dict, scenes: dict, out: pathlib.Path) -> None:
    """Write the numbers the figures show, per precompact, into ``out/yield_surfaces.md``
    (atomically): the loading point, the uniaxial strengths (psi = -60: Sigma1 = 0;
    psi = 150: Sigma2 = 0), the vertex measures of ``vertex_at``, for a hydrostatic Stage II
    precompact the radius of each FE point over that of the slip-line fields G-K along its
    ray (Sec. 4.5), and the probe's wall time."""
    import os

    from compaction.analytical.yield_surfaces import slipline_yield_surface_stage2

    lines = ["# FE yield surfaces (demos/fe_yield_surfaces.py)", "",
             f"{time.strftime('%Y-%m-%d')}; stresses over sigma_Y. Radius / G-K: |Sigma| of the FE points over "
             "the Stage II slip-line surface's along the same ray (hydrostatic D >= 0.95).", "",
             "| path | D | mesh | cell | loading point | uniaxial (psi = -60, 150) | cone psi | chord angle | "
             "radius / G-K | probes run | wall s |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for (path, D), d in data.items():
        t, SL = d["yield_points"], d["unload"]["Sigma_loaded"]
        ok = t["done"] > 0
        psi, S1, S2 = t["psi"][ok], t["Sigma1"][ok], t["Sigma2"][ok]
        v = vertex_at(SL, psi, S1, S2)
        uni = [f"{abs(S2[psi == -60.0][0]):.3f}" if np.any(psi == -60.0) else "-",
               f"{abs(S1[psi == 150.0][0]):.3f}" if np.any(psi == 150.0) else "-"]
        ratio = "-"
        if path == "hydrostatic" and D >= 0.95:
            s = slipline_yield_surface_stage2(D, num=361)
            r = radius_ratio(S1, S2, s.sigma1, s.sigma2)
            ratio = f"{r.min():.3f}-{r.max():.3f}"
        cone = f"{v.cone[0]:g}..{v.cone[1]:g}" if v.cone else "-"
        cell = "eighth, probed mirrored" if d["precompact"]["attrs"].get("cell") == "eighth" else "quarter"
        mesh = scenes[path, D].mesh.size
        run = sum(bool(np.isnan(float(p["attrs"].get("mirror_of", np.nan)))) for p in d["probes"].values())
        lines.append(f"| {path} | {D} | {mesh} | {cell} | ({SL[0]:.3f}, {SL[1]:.3f}) | {uni[0]}, {uni[1]} | {cone} | "
                     f"{v.angle:.0f} deg | {ratio} | {run} of {len(d['probes'])} | {d['attrs'].get('wall_time', float('nan')):.1f} |")
    out.mkdir(parents=True, exist_ok=True)
    tmp = out / "yield_surfaces.md.partial"
    tmp.write_text("\n".join(lines) + "\n")
    os.replace(tmp, out / "yield_surfaces.md")
    print(f"{out / 'yield_surfaces.md'}")


def figure18(data, out):
    """Fig. 18: every FE surface, (a) in (Sigma1, Sigma2), (b) as (Sigma1 - Sigma2)/2
    against (Sigma1 + Sigma2)/2, hydrostatic solid, closed-die dashed."""
    fig, axs = plt.subplots(1, 2, figsize=(11, 5))
    densities = sorted({D for _, D in data})
    colors = {D: f"C{i}" for i, D in enumerate(densities)}
    for (path, D), d in sorted(data.items()):
        t = d["yield_points"]
        ok = t["done"] > 0
        P = closed_surface({k: t[k][ok] for k in ("Sigma1", "Sigma2")})
        ls = "-" if path == "hydrostatic" else "--"
        axs[0].plot(-P[:, 0], -P[:, 1], ls, color=colors[D], lw=1.4, label=f"{path} D = {D}")
        axs[1].plot(0.5 * (P[:, 0] + P[:, 1]), 0.5 * (P[:, 0] - P[:, 1]), ls, color=colors[D], lw=1.4,
                    label=f"{path} D = {D}")
        SL = d["unload"]["Sigma_loaded"]
        for ax, xy in ((axs[0], (-SL[0], -SL[1])), (axs[1], (0.5 * (SL[0] + SL[1]), 0.5 * (SL[0] - SL[1])))):
            ax.plot(*xy, "*", color=colors[D], ms=9, mec="k")
    axs[0].set_xlabel(r"$-\Sigma_1/\sigma_Y$")
    axs[0].set_ylabel(r"$-\Sigma_2/\sigma_Y$")
    axs[0].set_aspect("equal")
    axs[0].set_xlim(left=0)
    axs[0].set_ylim(bottom=0)
    axs[1].set_xlabel(r"$\Sigma_m/\sigma_Y = (\Sigma_1 + \Sigma_2)/2\sigma_Y$")
    axs[1].set_ylabel(r"$\Sigma_d/\sigma_Y = (\Sigma_1 - \Sigma_2)/2\sigma_Y$")
    axs[1].set_aspect("equal")
    for ax in axs:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Fig. 18 (FE): yield surfaces after hydrostatic (solid) and closed-die (dashed) "
                 "compaction; stars: loading points", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "fig18_fe_yield_surfaces.png", dpi=DPI)
    plt.close(fig)
    print("fig18_fe_yield_surfaces.png")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", default="out/fe_probe")
    ap.add_argument("--out", default="docs/img/fe")
    ap.add_argument("--mesh-size", type=float, default=None)
    ap.add_argument("--stage2", action="store_true",
                    help="also D = 0.95, 0.98, hydrostatic and closed-die (Figs. 13, 17b, 18)")
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    mesh = 0.05 if args.quick and args.mesh_size is None else args.mesh_size
    settings = ProbeSettings(angles=QUICK_ANGLES) if args.quick else ProbeSettings()
    runs, out = pathlib.Path(args.runs), pathlib.Path(args.out)
    t0 = time.perf_counter()
    wanted = [("hydrostatic", 0.80), ("hydrostatic", 0.85), ("closed-die", 0.80), ("closed-die", 0.85)]
    if args.stage2:
        wanted += [(p, D) for p in ("hydrostatic", "closed-die") for D in (0.95, 0.98)]
    data, scenes = {}, {}
    for path, D in wanted:
        say(f"{path} D = {D}")
        scenes[path, D] = case_scene(path, D, mesh)
        data[path, D] = run_case(scenes[path, D], settings, runs / f"{path}_D{D:.2f}")
    failed = [k for k, d in data.items() if not d["attrs"]["complete"]]
    from compaction.compat import MPI

    if MPI.COMM_WORLD.rank != 0:  # the drawing is rank 0's
        return 1 if failed else 0
    figure([("hydrostatic", D, data["hydrostatic", D]) for D in (0.80, 0.85)],
           "Fig. 9 (FE): hydrostatic precompacts", "fig09_fe_yield_surfaces.png", out)
    figure([("closed-die", D, data["closed-die", D]) for D in (0.80, 0.85)],
           "Fig. 17a (FE): closed-die precompacts", "fig17a_fe_yield_surfaces.png", out)
    if args.stage2:
        figure([("hydrostatic", D, data["hydrostatic", D]) for D in (0.95, 0.98)],
               "Fig. 13 (FE): Stage II hydrostatic precompacts", "fig13_fe_yield_surfaces.png", out, stage2=True)
        figure([("closed-die", D, data["closed-die", D]) for D in (0.95, 0.98)],
               "Fig. 17b (FE): Stage II closed-die precompacts", "fig17b_fe_yield_surfaces.png", out,
               stage2=True, gurson_only=True)
        figure18(data, out)
    summary(data, scenes, out)
    print(f"total {time.perf_counter() - t0:.1f} s")
    if failed:
        print(f"incomplete (some probes failed): {failed}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
