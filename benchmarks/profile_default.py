"""Where the time of a run goes: cProfile and PETSc's event log over one scene.

    .venv/bin/python benchmarks/profile_default.py                 # the default scene
    .venv/bin/python benchmarks/profile_default.py --D 0.85 --N 0.3
    .venv/bin/python benchmarks/profile_default.py --D 0.80 --mesh-size 0.0125 --tag size0.0125_D0.80

Runs the scene in this process twice: once to compile the forms into the JIT cache (its
wall time is reported as "first run"), then profiled. The table splits the profiled run's
wall time into set-up (mesh, forms, spaces), the Newton iterations (residual assembly,
the return map, Jacobian assembly, LU factorisation and solve, the line search's extra
residuals, the SNES/petsc4py overhead), what is measured after each increment, the history
output, and the rest (Python in the stepping loop). Writes benchmarks/results/profile_<tag>.md
(atomically) and prints it.
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import re
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))


def _petsc_events(text: str) -> dict[str, tuple[int, float]]:
    """(count, seconds) per event of a PETSc -log_view text."""
    out = {}
    for line in text.splitlines():
        m = re.match(r"^(\w+)\s+(\d+)\s+[\d.]+\s+([\d.e+-]+)\s", line)
        if m:
            out[m.group(1)] = (int(m.group(2)), float(m.group(3)))
    return out


def _cum(stats: pstats.Stats, pattern: str) -> tuple[int, float]:
    """(calls, cumulative seconds) of the outermost function whose 'file:line(name)'
    matches (several match when one calls another, e.g. the two history appends)."""
    best = (0, 0.0)
    for (file, line, name), (cc, nc, tt, ct, callers) in stats.stats.items():
        if re.search(pattern, f"{file}:{line}({name})") and ct > best[1]:
            best = (nc, ct)
    return best


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene", nargs="?", help="scene TOML (default: the built-in default scene)")
    ap.add_argument("--D", type=float)
    ap.add_argument("--N", type=float)
    ap.add_argument("--mesh-size", type=float, help="mesh.size (element size on the free surface / R0)")
    ap.add_argument("--tag", default="default")
    ap.add_argument("--out", default=str(HERE / "results"))
    args = ap.parse_args()

    from compaction.compat import PETSc, software_versions
    from compaction.scene import Scene, edit, load_scene
    from compaction.simulation import run

    scene = load_scene(args.scene) if args.scene else Scene()
    edits = {"output.progress": False}
    if args.D is not None:
        edits["path.target_density"] = args.D
    if args.N is not None:
        edits["material.N"] = args.N
    if args.mesh_size is not None:
        edits["mesh.size"] = args.mesh_size
    scene = edit(scene, edits)

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        run(scene, Path(tmp) / "first")
        t_first = time.perf_counter() - t0
        PETSc.Log.begin()
        prof = cProfile.Profile()
        t0 = time.perf_counter()
        prof.enable()
        result = run(scene, Path(tmp) / "profiled")
        prof.disable()
        wall = time.perf_counter() - t0
        log = Path(tmp) / "log_view.txt"
        viewer = PETSc.Viewer().createASCII(str(log))
        PETSc.Log.view(viewer)
        viewer.destroy()
        events = _petsc_events(log.read_text())
    stats = pstats.Stats(prof)
    its = result.total_iterations
    rows = []

    def add(what, calls, secs, note=""):
        rows.append((what, calls, secs, note))

    add("set-up: mesh, spaces, forms (cached JIT), solver", *_cum(stats, r"simulation.py:\d+\(__init__\)"))
    res_calls, res_secs = _cum(stats, r"newton.py:\d+\(_residual\)")
    ret_calls, ret_secs = _cum(stats, r"material.py:\d+\(refresh\)")
    add("residual: assembly + return map", res_calls, res_secs, f"{res_calls / max(its, 1):.2f} per iteration")
    add("  of which the numpy return map (N > 0)", ret_calls, ret_secs)
    jac_calls, jac_secs = _cum(stats, r"newton.py:\d+\(_jacobian\)")
    # each assembly is factorised once; the other calls keep the last LU (factorisation_reuse)
    assemblies = events.get("MatLUFactorNum", (jac_calls, 0.0))[0]
    kept = jac_calls - assemblies
    add("Jacobian assembly", jac_calls, jac_secs,
        f"{kept} of the calls kept the last LU (no assembly)" if kept > 0 else "")
    for ev, label in (("MatLUFactorNum", "LU factorisation (numeric, MUMPS)"), ("MatLUFactorSym", "LU symbolic analysis"),
                      ("MatSolve", "LU triangular solves")):
        n, s = events.get(ev, (0, 0.0))
        add(label, n, s)
    snes_calls, snes_secs = _cum(stats, r"newton.py:\d+\(solve\)")
    accounted = res_secs + jac_secs + sum(events.get(e, (0, 0.0))[1] for e in ("MatLUFactorNum", "MatLUFactorSym", "MatSolve"))
    add("SNES and line search overhead (rest of the solves)", snes_calls, snes_secs - accounted)
    add("measurement after each increment (Eqs. 2-6)", *_cum(stats, r"measures.py:\d+\(cell_measures\)"))
    add("history output (HDF5 row, flush)", *_cum(stats, r"history.py:\d+\(append\)"))
    add("commit (state, mesh motion)", *_cum(stats, r"increment.py:\d+\(commit\)"))
    listed = sum(r[2] for r in rows if not r[0].startswith("  "))
    add("rest (stepping loop, predictor, Python)", 0, wall - listed)

    versions = software_versions()
    lines = [f"# Profile of `{args.tag}` ({time.strftime('%Y-%m-%d')})", "",
             f"Scene: {scene.name}, mesh.size {scene.mesh.size:g}, to D = {scene.path.target_density}; "
             f"{os.uname().nodename}, "
             f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} at the end; "
             f"dolfinx {versions['dolfinx']}, PETSc {versions['petsc']}.", "",
             f"First run (forms compiled into the JIT cache if not there): {t_first:.1f} s. "
             f"Profiled run: {wall:.1f} s, {result.increments} increments, {result.newton_iterations} Newton "
             f"iterations (+{result.failed_iterations} in {result.cutbacks} cut-back attempts), "
             f"{1e3 * wall / max(its, 1):.1f} ms per iteration.", "",
             "| what | calls | seconds | share | note |", "|---|---|---|---|---|"]
    for what, calls, secs, note in rows:
        lines.append(f"| {what} | {calls} | {secs:.2f} | {100 * secs / wall:.0f} % | {note} |")
    def each(event):  # ms per call of a PETSc event
        n, secs = events.get(event, (0, 0.0))
        return 1e3 * secs / max(n, 1)

    lines += ["", f"Each: {1e3 * jac_secs / max(assemblies, 1):.1f} ms per Jacobian assembly, "
              f"{each('MatLUFactorNum'):.1f} ms per factorisation, {each('MatSolve'):.1f} ms per pair of "
              f"triangular solves, {1e3 * res_secs / max(res_calls, 1):.1f} ms per residual."]
    text = "\n".join(lines) + "\n"
    from compaction.workshare import atomic_write

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write(out / f"profile_{args.tag}.md", text)
    print(text)


if __name__ == "__main__":
    main()
