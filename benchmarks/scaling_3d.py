"""Time per Newton iteration against dofs on the octant of the cubic array of spheres, for
MUMPS LU and for GMRES-GAMG, on 1 and 2 ranks (issue 11).

    .venv/bin/python benchmarks/scaling_3d.py                       # the default ladder
    .venv/bin/python benchmarks/scaling_3d.py --sizes 0.13:0.25,0.1:0.25 --ranks 1
    .venv/bin/python benchmarks/scaling_3d.py --report              # only rewrite the table

The scene: octant, hydrostatic, N = 0, yield strain 1e-3, four increments of 5e-3 in the path
parameter from the undeformed cell (to D = 0.542, contact radius ~0.2 R0, the contact zones
plastic), so every Newton iteration has the work of a compaction increment (a moving active
set, plastic points) without the hours it takes to compact the finer meshes further. The
first increment is left out of the timing (it holds MUMPS's symbolic analysis and PETSc's
first set-ups); the time of an iteration is that of ``IncrementSolver.solve`` divided by its
iterations: residual and Jacobian assembly, the linear solve (LU factorisation and solve, or
GAMG set-up and the GMRES iterations), the line search. Peak memory is each rank's maximum
resident set size, summed over the ranks.

Each case runs in its own process (``--one``, under ``mpiexec -n K``), so that its memory is
its own; results accumulate in benchmarks/results/scaling_3d.json (a case is re-run only when
asked for again) and the table benchmarks/results/scaling_3d.md is rewritten (atomically)
from them with power-law fits, the LU/GAMG crossover and the extrapolation to the converged
mesh on 64 ranks (the assumptions are stated in the table's text). What else ran on the
machine is recorded with every case (load average and the busiest other processes).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
RESULTS = HERE / "results"
JSON = RESULTS / "scaling_3d.json"
REPORT = RESULTS / "scaling_3d.md"

DEFAULT_SIZES = "0.13:0.25,0.1:0.25,0.075:0.25,0.06:0.25,0.045:0.25,0.035:0.25,0.028:0.25"
STEP = 5e-3
INCREMENTS = 4


# --------------------------------------------------------------------------- one case (worker)


def _scene(size: float, ratio: float, solver: str):
    from compaction.cells.paths import StrainPath3, path_direction_3d
    from compaction.scene import Scene, edit

    base = {"array.kind": "cubic-spheres", "material.yield_strain": 1e-3, "mesh.cell": "octant",
            "mesh.size": size, "mesh.contact_ratio": ratio, "output.progress": False,
            "solver.initial_increment": STEP, "solver.max_increment": STEP, "solver.grow": 1.0,
            "solver.linear_solver": solver}
    scene = edit(Scene(), {**base, "path.target_density": 0.6})
    path = StrainPath3.proportional(path_direction_3d(scene))
    return edit(scene, {"path.target_density": path.density(INCREMENTS * STEP)})


def _load():
    """Load average and the busiest processes other than this benchmark (what else ran)."""
    load = os.getloadavg()
    try:
        ps = subprocess.run(["ps", "-eo", "pcpu,rss,args", "--sort=-pcpu"], capture_output=True, text=True,
                            timeout=10).stdout.splitlines()[1:]
    except (OSError, subprocess.SubprocessError):  # pragma: no cover
        ps = []
    others = [" ".join(line.split()[:2] + [" ".join(line.split()[2:])[:70]]) for line in ps
              if "scaling_3d" not in line and line.split() and float(line.split()[0]) >= 5.0][:6]
    return {"load": [round(x, 2) for x in load], "others": others}


def run_one(size: float, ratio: float, solver: str) -> dict:
    from compaction.compat import MPI, PETSc
    from compaction.simulation import advance, make_cell, step_control

    comm = MPI.COMM_WORLD
    before = _load() if comm.rank == 0 else None
    PETSc.Log.begin()
    t0 = time.perf_counter()
    scene = _scene(size, ratio, solver)
    cell = make_cell(scene, comm)
    setup = time.perf_counter() - t0
    timed = []  # (seconds, Newton iterations, Krylov iterations) per increment
    solve = cell.solver.solve

    def timed_solve():
        t = time.perf_counter()
        result = solve()
        if result.converged:
            timed.append((time.perf_counter() - t, result.iterations, cell.solver.snes.getLinearSolveIterations()))
        return result

    cell.solver.solve = timed_solve
    path, t_end = cell.compaction_path()
    t1 = time.perf_counter()
    advance(cell, path, t_end, step_control(scene))
    march = time.perf_counter() - t1
    row = cell.measure(path, t_end)
    events = {}
    for name in ("KSPSolve", "PCSetUp", "SNESFunctionEval", "SNESJacobianEval"):
        info = PETSc.Log.Event(name).getPerfInfo()
        events[name] = comm.allreduce(float(info["time"]), op=MPI.MAX)
    rss = comm.allgather(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024**2)  # GB
    V = cell.problem.V
    out = {
        "size": size, "ratio": ratio, "solver": cell.linear_solver, "ranks": comm.size,
        "dofs": V.dofmap.index_map.size_global * V.dofmap.index_map_bs,
        "cells": cell.cell.mesh.topology.index_map(3).size_global,
        "setup_s": setup, "march_s": march,
        "increments": [list(x) for x in timed],
        "time_per_iteration_s": sum(x[0] for x in timed[1:]) / max(1, sum(x[1] for x in timed[1:])),
        "newton_per_increment": sum(x[1] for x in timed[1:]) / max(1, len(timed) - 1),
        "krylov_per_newton": sum(x[2] for x in timed[1:]) / max(1, sum(x[1] for x in timed[1:])),
        "events_s": events,
        "peak_rss_gb_sum": sum(rss), "peak_rss_gb_max": max(rss),
        "Sigma_m": row["Sigma_m"], "D": row["D"],
        "machine_before": before, "machine_after": _load() if comm.rank == 0 else None,
        "date": time.strftime("%Y-%m-%d %H:%M"),
    }
    cell.destroy()
    return out


# --------------------------------------------------------------------------- driver


def _read() -> list[dict]:
    return json.loads(JSON.read_text()) if JSON.exists() else []


def _write_atomic(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".partial")
    tmp.write_text(text)
    os.replace(tmp, path)


def _key(r):
    return (round(r["size"], 6), round(r["ratio"], 6), r["solver"], r["ranks"])


def _store(result: dict) -> None:
    rows = [r for r in _read() if _key(r) != _key(result)] + [result]
    rows.sort(key=lambda r: (r["solver"], r["ranks"], r["dofs"]))
    _write_atomic(JSON, json.dumps(rows, indent=1) + "\n")


#: the fits use the largest meshes measured: the exponents change with size (LU's grows as
#: the fill of the 3D factor takes over, GAMG's falls as its set-up stops dominating), and
#: what is extrapolated is the large end
FIT_MESHES = 3


def _fit(rows, key="time_per_iteration_s"):
    """(exponent, prefactor) of y = c dofs^k by least squares in log-log over the largest
    ``FIT_MESHES`` of ``rows``."""
    import numpy as np

    rows = sorted(rows, key=lambda r: r["dofs"])[-FIT_MESHES:]
    if len(rows) < 2:
        return None
    x = np.log([r["dofs"] for r in rows])
    y = np.log([r[key] for r in rows])
    k, logc = np.polyfit(x, y, 1)
    return float(k), float(np.exp(logc))


#: what the extrapolation is made for: (dofs of the octant, what that mesh is). Counted with
#: cells.spheres.sphere_cell_mesh (P2 octant) on this machine.
EXTRAPOLATE = (
    (54_216, "the octant at the finest wedge-ladder rung's resolution (mesh.size 0.07, contact_ratio 0.15; "
             "benchmarks/results/sphere_ladder.md: within 1 % of the rung before at D = 0.60-0.80)"),
    (713_571, "the octant meshed as the 2D default cell (mesh.size 0.025, contact_ratio 0.5)"),
)
#: a compaction to D = 0.80 on the octant, benchmarks/results/octant_vs_wedge.md (mesh.size 0.1):
#: increments and Newton iterations per increment (the count hardly changes with the mesh:
#: 284-285 increments to D = 0.85 on every rung of the wedge ladder)
RUN_INCREMENTS, RUN_NEWTON_PER_INCREMENT = 253, 3.7
#: ranks of the extrapolation
RANKS_FAR = 64


def report(converged_dofs: int | None = None, converged_note: str = "") -> str:
    import numpy as np

    rows = _read()
    lines = ["# Time per Newton iteration against dofs, octant of the cubic array of spheres", "",
             "Written by `benchmarks/scaling_3d.py` (see its docstring for the scene and what is timed).",
             "Octant, hydrostatic, N = 0, yield strain 1e-3, P2 tetrahedra, 4 increments of 5e-3 (timed: 2-4).",
             "LU = MUMPS (`preonly`); GAMG = GMRES(150), rtol 1e-8, smoothed aggregation with the six",
             "rigid-body modes, Chebyshev/Jacobi smoothing (`compaction.solver.linear`).", "",
             "| mesh size:ratio | cells | dofs | solver | ranks | s / Newton it | Newton its / incr. | Krylov its / Newton it | KSPSolve share | peak RSS GB (sum) | load avg (1 min) | Sigma_m |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: (r["dofs"], r["solver"], r["ranks"])):
        its = sum(x[1] for x in r["increments"][1:])
        share = r["events_s"]["KSPSolve"] / max(1e-12, r["time_per_iteration_s"] * its)
        lines.append(f"| {r['size']:g}:{r['ratio']:g} | {r['cells']} | {r['dofs']} | {r['solver']} | {r['ranks']} | "
                     f"{r['time_per_iteration_s']:.3g} | {r['newton_per_increment']:.2f} | {r['krylov_per_newton']:.1f} | "
                     f"{share:.0%} | {r['peak_rss_gb_sum']:.2f} | {r['machine_before']['load'][0]:.1f} | {r['Sigma_m']:.5f} |")
    lines += ["", "## Fits t = c dofs^k (per Newton iteration)", ""]
    fits = {}
    for solver in ("lu", "gmres-gamg"):
        for ranks in (1, 2):
            sel = sorted((r for r in rows if r["solver"] == solver and r["ranks"] == ranks), key=lambda r: r["dofs"])
            f = _fit(sel)
            if f:
                fits[(solver, ranks)] = f
                used = sel[-FIT_MESHES:]
                lines.append(f"- {solver}, {ranks} rank(s): k = {f[0]:.2f} over {used[0]['dofs']}-{used[-1]['dofs']} dofs "
                             f"(the largest {len(used)} of {len(sel)} meshes)")
    for ranks in (1, 2):
        if ("lu", ranks) in fits and ("gmres-gamg", ranks) in fits:
            (k1, c1), (k2, c2) = fits[("lu", ranks)], fits[("gmres-gamg", ranks)]
            lu_rows = [r for r in rows if r["solver"] == "lu" and r["ranks"] == ranks]
            largest = max(r["dofs"] for r in lu_rows)
            cross = (c2 / c1) ** (1.0 / (k1 - k2)) if k2 < k1 else float("inf")
            if cross <= 100 * largest:  # GAMG's time grows more slowly: the fits cross once, above which GAMG wins
                cross = (c2 / c1) ** (1.0 / (k1 - k2))
                where = "(within the measured range)" if cross <= largest else "(an extrapolation of the fits)"
                lines.append(f"- crossover ({ranks} rank(s)): GAMG is faster than LU above about {cross:,.0f} dofs {where}")
            else:  # no crossover within 100x the measured meshes: not one to quote
                ratio = (c2 / c1) * largest ** (k2 - k1)
                lines.append(f"- no crossover ({ranks} rank(s)) within 100x the largest measured mesh: k {k2:.2f} "
                             f"(GAMG) against {k1:.2f} (LU); by the fits GAMG is {ratio:.1f}x slower at {largest} dofs")
    same = {}
    for r in rows:
        same.setdefault((round(r["size"], 6), r["solver"]), {})[r["ranks"]] = r
    effs = []
    for (size, solver), by in sorted(same.items()):
        if 1 in by and 2 in by:
            e = by[1]["time_per_iteration_s"] / (2 * by[2]["time_per_iteration_s"])
            effs.append((solver, by[1]["dofs"], e))
    if effs:
        lines += ["", "## Two ranks against one (parallel efficiency t1 / (2 t2))", ""]
        lines += [f"- {s}, {d} dofs: {e:.2f}" for s, d, e in effs]
    lines += ["", "## Machine", "",
              "Two cores, shared: every case records the 1-minute load average when it started and the",
              "other processes using >= 5 % CPU. Times here are therefore upper bounds, and the 2-rank",
              "runs competed with the other jobs for the same two cores."]
    seen = set()
    for r in rows:
        for o in (r["machine_before"] or {}).get("others", []):
            name = o.split(" ", 2)[-1][:60]
            if name not in seen:
                seen.add(name)
    if seen:
        lines += ["", "Other processes seen during the cases:", ""] + [f"- `{s}`" for s in sorted(seen)[:15]]
    lu1 = [r for r in rows if r["solver"] == "lu" and r["ranks"] == 1]
    mem = _fit(lu1, "peak_rss_gb_sum")
    extrapolate = list(EXTRAPOLATE) + ([(converged_dofs, converged_note or "given on the command line")]
                                       if converged_dofs else [])
    if ("gmres-gamg", 1) in fits and ("lu", 1) in fits:
        e_gamg = [e for s_, _, e in effs if s_ == "gmres-gamg"]
        e_lo, e_hi = (min(e_gamg), min(1.0, max(e_gamg))) if e_gamg else (1.0, 1.0)
        (k_lu, c_lu), (k_g, c_g) = fits[("lu", 1)], fits[("gmres-gamg", 1)]
        krylov = [r["krylov_per_newton"] for r in sorted((r for r in rows if r["solver"] == "gmres-gamg"
                                                          and r["ranks"] == 1), key=lambda r: r["dofs"])]
        lines += ["", f"## Extrapolation to the converged mesh, and to {RANKS_FAR} ranks", "",
                  f"From the fits above (largest {FIT_MESHES} meshes, 1 rank) and the LU memory fit "
                  + (f"(peak RSS, sum over ranks, k = {mem[0]:.2f})" if mem else "(none)") + ". What it assumes: "
                  "(1) the power laws hold beyond the largest measured mesh (LU's exponent grew with size here, "
                  "so its time is if anything underestimated; GAMG's Krylov count grew from "
                  f"{krylov[0]:.0f} to {krylov[-1]:.0f} per Newton iteration over the measured meshes and is "
                  "assumed to keep growing as it did); "
                  f"(2) on {RANKS_FAR} ranks GAMG keeps a parallel efficiency between the lowest and the highest "
                  f"measured here on 2 ranks ({e_lo:.2f}-{e_hi:.2f}, capped at 1: the two cores share one memory "
                  "bus, and the runs did not all see the same load, see the load column), which ignores that "
                  "GAMG's coarse levels do not shrink with the ranks; LU is not extrapolated in ranks, because "
                  "a sparse direct factorisation does not distribute to 64 ranks the way a V-cycle does "
                  "(MUMPS's 2-rank efficiency here: " + ", ".join(f"{e:.2f}" for s_, _, e in effs if s_ == "lu") + "); "
                  f"(3) a compaction to D = 0.80 takes {RUN_INCREMENTS} increments x {RUN_NEWTON_PER_INCREMENT} "
                  "Newton iterations, as the octant did on mesh.size 0.1 (the count hardly changes with the mesh).", ""]
        for dofs, what in extrapolate:
            t_lu, t_g = c_lu * dofs**k_lu, c_g * dofs**k_g
            fast, slow = t_g / (RANKS_FAR * e_hi), t_g / (RANKS_FAR * e_lo)
            n_it = RUN_INCREMENTS * RUN_NEWTON_PER_INCREMENT
            gb = f"{mem[1] * dofs ** mem[0]:.2g} GB" if mem else "?"
            lines.append(f"- {dofs:,} dofs, {what}: LU {t_lu:.3g} s per Newton iteration on 1 rank ({gb}), "
                         f"{t_lu * n_it / 3600:.2g} h per compaction; GAMG {t_g:.3g} s on 1 rank, "
                         f"{fast:.2g}-{slow:.2g} s on {RANKS_FAR} ranks, {fast * n_it / 60:.3g}-{slow * n_it / 60:.3g} "
                         "min per compaction.")
    text = "\n".join(lines) + "\n"
    _write_atomic(REPORT, text)
    return text


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--one", nargs=3, metavar=("SIZE", "RATIO", "SOLVER"), help="(worker) run one case")
    ap.add_argument("--json", help="(worker) write the result here")
    ap.add_argument("--sizes", default=DEFAULT_SIZES, help="size:ratio,... (mesh.size, mesh.contact_ratio)")
    ap.add_argument("--solvers", default="lu,gmres-gamg")
    ap.add_argument("--ranks", default="1,2")
    ap.add_argument("--lu-memory-gb", type=float, default=18.0,
                    help="skip LU where the fit of the measured peak memory predicts more than this")
    ap.add_argument("--report", action="store_true", help="only rewrite the table from the stored results")
    ap.add_argument("--converged-dofs", type=int, help="dofs of the converged mesh, for the extrapolation")
    ap.add_argument("--converged-note", default="", help="what the converged mesh is and what is assumed")
    args = ap.parse_args()
    if args.one:
        size, ratio, solver = float(args.one[0]), float(args.one[1]), args.one[2]
        result = run_one(size, ratio, solver)
        from compaction.compat import MPI

        if MPI.COMM_WORLD.rank == 0:
            _write_atomic(Path(args.json), json.dumps(result))
        return
    if not args.report:
        py = sys.executable
        mpiexec = str(Path(py).with_name("mpiexec"))
        for ranks in (int(r) for r in args.ranks.split(",")):
            for item in args.sizes.split(","):
                size, ratio = (float(v) for v in item.split(":"))
                for solver in args.solvers.split(","):
                    if solver == "lu" and _lu_too_big(size, ratio, ranks, args.lu_memory_gb):
                        print(f"skip lu {size}:{ratio} on {ranks}: predicted memory above {args.lu_memory_gb} GB", flush=True)
                        continue
                    tmp = RESULTS / f".scaling_3d_case_{os.getpid()}.json"
                    cmd = [mpiexec, "-n", str(ranks), py, str(Path(__file__).resolve()), "--one", str(size), str(ratio),
                           solver, "--json", str(tmp)]
                    env = {**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
                    t = time.perf_counter()
                    proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
                    if proc.returncode != 0 or not tmp.exists():
                        print(f"FAILED {size}:{ratio} {solver} on {ranks}: {proc.stderr[-2000:]}", flush=True)
                        continue
                    result = json.loads(tmp.read_text())
                    tmp.unlink()
                    _store(result)
                    print(f"{size}:{ratio} {solver} on {ranks}: {result['dofs']} dofs, "
                          f"{result['time_per_iteration_s']:.3g} s/it, {result['peak_rss_gb_sum']:.2f} GB, "
                          f"{time.perf_counter() - t:.0f} s wall", flush=True)
    print(report(args.converged_dofs, args.converged_note))


def _lu_too_big(size, ratio, ranks, limit_gb) -> bool:
    """Whether LU on this mesh is predicted (power law in 1/size through the measured LU
    cases) to need more than ``limit_gb``."""
    import numpy as np

    lu = [r for r in _read() if r["solver"] == "lu" and r["ranks"] == ranks and abs(r["ratio"] - ratio) < 1e-9]
    if len(lu) < 2:
        return False
    x = np.log([1.0 / r["size"] for r in lu])
    y = np.log([r["peak_rss_gb_sum"] for r in lu])
    k, c = np.polyfit(x, y, 1)
    return float(np.exp(c) * (1.0 / size) ** k) > limit_gb


if __name__ == "__main__":
    main()
