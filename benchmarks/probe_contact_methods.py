"""The yield-surface probe with each contact method: Nitsche's surface against the penalty's.

    .venv/bin/python benchmarks/probe_contact_methods.py                       # D = 0.85, mesh 0.05, 17 angles
    .venv/bin/python benchmarks/probe_contact_methods.py --mesh-size 0.025 --angles=-60,0,45 --cases penalty,symmetric

For each contact method of ``contact_methods.CASES`` (the penalty with gamma0 = 1 and 10,
Nitsche symmetric, skew and plain with gamma0 = 100) it probes the yield surface of the
hydrostatic precompact (``compaction.probe.probe_yield_surface``: compact, unload, reload
along every angle psi, limit yield by the tangent criterion) and compares each yield point
with the first case's at the same psi: the relative difference of |Sigma| = (Sigma1^2 +
Sigma2^2)^1/2 (positive: outside the first case's surface). Why it is worth a table: the
probe reloads a sprung-back contact, where Nitsche and the penalty resolve the contact edge
differently, so agreement of the compaction histories (contact_methods.py) does not by
itself carry over to the surfaces.

Writes benchmarks/results/probe_contact_methods_D<D>_size<size>.md atomically (the table,
per-angle differences, wall times and Newton iterations; the machine and the load) and
prints it. Run it alone on the machine: wall times are part of the table.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

from contact_methods import CASES  # noqa: E402


def probe(name: str, D: float, size: float, angles, work: Path) -> dict:
    from compaction.probe import ProbeSettings, probe_yield_surface
    from compaction.scene import Scene, edit

    scene = edit(Scene(), {"path.target_density": D, "mesh.size": size, "output.progress": False, **CASES[name]})
    t0 = time.perf_counter()
    result = probe_yield_surface(scene, work / name, ProbeSettings(angles=tuple(angles)))
    wall = time.perf_counter() - t0
    points = {p.psi: p.yield_point for p in result.probes}
    return dict(case=name, wall=wall, failure=result.failure, points=points,
                done=sum(p.status == "done" for p in result.probes), total=len(result.probes),
                iterations=sum(p.newton_iterations for p in result.probes),
                increments=sum(p.increments for p in result.probes))


def radius(point) -> float:
    return math.hypot(point.Sigma1, point.Sigma2) if point is not None else math.nan


def table(rows, args, argv) -> str:
    from compaction.compat import software_versions

    v = software_versions()
    ref = rows[0]
    lines = [f"# The yield-surface probe with each contact method (hydrostatic precompact D = {args.D}, "
             f"mesh size {args.mesh_size})", "",
             f"Measured {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} with `python "
             f"benchmarks/probe_contact_methods.py {argv}`, one probe surface at a time; {os.cpu_count()} cores, "
             f"load average {os.getloadavg()[0]:.1f} at the end; dolfinx {v['dolfinx']}, PETSc {v['petsc']}.",
             f"Difference: |Sigma| at limit yield against {ref['case']}'s at the same psi (positive: outside). "
             "Newton iterations and increments: the probes' reloading only (the precompaction not counted).", "",
             "| case | yield points | difference: min / max over psi | wall s | reload increments | reload Newton its |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        d = [100 * (radius(r["points"].get(a)) / radius(ref["points"].get(a)) - 1) for a in args.angles]
        d = [x for x in d if not math.isnan(x)]
        span = f"{min(d):+.2f} / {max(d):+.2f} %" if d else "-"
        note = f" (failed: {r['failure']})" if r["failure"] else ""
        lines.append(f"| {r['case']} | {r['done']} of {r['total']}{note} | {span} | {r['wall']:.1f} | "
                     f"{r['increments']} | {r['iterations']} |")
    lines += ["", "Per angle (difference against " + ref["case"] + ", %):", "",
              "| psi | " + " | ".join(r["case"] for r in rows[1:]) + " |", "|---|" + "---|" * (len(rows) - 1)]
    for a in args.angles:
        r0 = radius(ref["points"].get(a))
        cells = [f"{100 * (radius(r['points'].get(a)) / r0 - 1):+.2f}" for r in rows[1:]]
        lines.append(f"| {a:g} | " + " | ".join(c.replace("nan", "-") for c in cells) + " |")
    return "\n".join(lines) + "\n"


def main():
    from compaction.probe import DEFAULT_ANGLES
    from compaction.workshare import atomic_write

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--D", type=float, default=0.85, help="density of the hydrostatic precompact")
    ap.add_argument("--mesh-size", type=float, default=0.05, help="mesh.size (contact ratio the default)")
    ap.add_argument("--angles", default=",".join(f"{a:g}" for a in DEFAULT_ANGLES), help="probe angles psi, deg")
    ap.add_argument("--cases", default=",".join(CASES), help="comma-separated, the first is the reference")
    ap.add_argument("--out", default=str(HERE / "results"))
    args = ap.parse_args()
    argv = " ".join(sys.argv[1:])
    args.angles = [float(a) for a in args.angles.split(",")]
    cases = args.cases.split(",")
    unknown = [c for c in cases if c not in CASES]
    if unknown:
        ap.error(f"--cases: {unknown} not among {list(CASES)}")
    with tempfile.TemporaryDirectory() as tmp:
        rows = []
        for name in cases:
            rows.append(probe(name, args.D, args.mesh_size, args.angles, Path(tmp)))
            print(f"{name}: {rows[-1]['done']} of {rows[-1]['total']} yield points, {rows[-1]['wall']:.1f} s",
                  flush=True)
    text = table(rows, args, argv)
    out = Path(args.out) / f"probe_contact_methods_D{args.D:g}_size{args.mesh_size:g}.md"
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(out, text)
    print(text)


if __name__ == "__main__":
    main()
