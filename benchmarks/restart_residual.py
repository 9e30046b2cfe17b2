"""Does every increment restart from the converged residual? (issue 13, "done when")

    .venv/bin/python benchmarks/restart_residual.py                 # the issue's four paths, mesh 0.05
    .venv/bin/python benchmarks/restart_residual.py --cases closed-die --variants skew
    .venv/bin/python benchmarks/restart_residual.py --cases closed-die-N0.3,psi30-N0.3 --name restart_residual_quarter_N0.3
    .venv/bin/python benchmarks/restart_residual.py --mesh 0.025:0.5 --cases hydrostatic \
        --variants symmetric --name restart_residual_default_mesh    # the default mesh

Nitsche needs the facet normal stress; if it came from a history of its own that the commit
moves (the old extrapolated history), each increment would start out of equilibrium at the
contact edges (~1e-2 sigma_Y R0 before, docs/fe_model.md). With the facet stress of
compaction/model/facet_stress.py the residual is a function of (du, committed cell history,
current mesh) only, so after a commit (mesh moved, du = 0, plates not yet moved) it must
equal the converged residual of the increment to round-off.

This checks that at *every* increment of whole runs, not at one as the test does
(tests/test_nitsche_plastic.py): each commit is wrapped to evaluate the residual at the
converged du before it and at du = 0 after it, and the largest |b_start - b_conv| over the
run is reported with the largest |b_conv| (the Newton stop is 1e-8 sigma_Y R0). The four
paths of the issue with their targets (hydrostatic N = 0 to 0.95 on the eighth cell,
closed-die N = 0 to 0.95 and psi = 30 to 0.90 on the quarter, hydrostatic N = 0.3 to 0.90),
every contact variant, on mesh 0.05 / 0.25 (the tests' mesh; the residual check is a
property of the discrete form, not of the resolution). Runs one at a time; writes
benchmarks/results/restart_residual.md atomically.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

from compaction.compat import dolfinx
from compaction.scene import Scene, with_changes
from compaction.simulation import UnitCell, advance, step_control
from compaction.strain_path import compaction_path
from compaction.solver.stepping import SolveFailure
from compaction.workshare import atomic_write

PATHS = {  # name: (path edits, material N, target D) -- the four runs
    "hydrostatic": ({"name": "hydrostatic"}, 0.0, 0.95),
    "closed-die": ({"name": "closed-die"}, 0.0, 0.95),
    "N0.3": ({"name": "hydrostatic"}, 0.3, 0.90),
    "psi30": ({"psi": 30.0}, 0.0, 0.90),
    # N > 0 on the quarter cell too (not among the four; --cases to run them)
    "closed-die-N0.3": ({"name": "closed-die"}, 0.3, 0.90),
    "psi30-N0.3": ({"psi": 30.0}, 0.3, 0.90),
}
DEFAULT_CASES = ("hydrostatic", "closed-die", "N0.3", "psi30")
VARIANTS = {"penalty": {"variant": "penalty"}, "symmetric": {"variant": "symmetric", "gamma0": 100.0},
            "skew": {"variant": "skew", "gamma0": 100.0}, "plain": {"variant": "plain", "gamma0": 100.0}}
MESH = {"size": 0.05, "contact_ratio": 0.25}
PENALTY_NOTE = ("The penalty's jump on the eighth cell (hydrostatic, N0.3) is its sliding-line penalty on y = x, "
                "which it integrates over the reference line (Discretisation.sliding_on_current_line is off with "
                "the penalty, compaction/model/increment.py): (stretch - 1) x the symmetry reaction; the quarter "
                "cell has no sliding line.")


def check_run(path_name: str, variant: str, mesh: dict = MESH) -> dict:
    path_edit, N, D = PATHS[path_name]
    scene = with_changes(Scene(), material={"N": N}, path={**path_edit, "target_density": D},
                         output={"progress": False}, mesh=mesh, contact=VARIANTS[variant])
    cell = UnitCell(scene)
    path, t_end = compaction_path(scene)
    solver, problem = cell.solver, cell.problem
    jumps, conv = [], []
    commit = problem.commit

    def checked_commit():
        b_conv = solver.residual(solver.x)
        commit()
        b_start = solver.residual()
        b_start.axpy(-1.0, b_conv)
        jumps.append(b_start.norm())
        conv.append(b_conv.norm())
        b_start.destroy()
        b_conv.destroy()

    problem.commit = checked_commit
    t0 = time.perf_counter()
    failure, t = None, None
    try:
        t = advance(cell, path, t_end, step_control(scene))
    except SolveFailure as e:
        failure, t = str(e).splitlines()[0], e.t
    D_reached = path.density(t) if t is not None else float("nan")
    cell.destroy()
    return dict(path=path_name, variant=variant, N=N, target=D, D_reached=D_reached, failure=failure,
                increments=len(jumps), max_jump=max(jumps, default=float("nan")),
                max_converged=max(conv, default=float("nan")), wall=time.perf_counter() - t0)


def table(rows, argv, mesh=MESH) -> str:
    lines = ["# Restart residual: |b(du = 0, after commit) - b(converged)| at every increment", "",
             f"Measured {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} with `python benchmarks/restart_residual.py"
             f"{' ' + argv if argv else ''}` on {platform.node() or '?'} ({os.cpu_count()} cores, shared), dolfinx "
             f"{dolfinx.__version__}. Mesh size {mesh['size']}, contact_ratio {mesh['contact_ratio']}; Nitsche "
             "gamma0 = 100, penalty gamma0 = 1.",
             "Norms in sigma_Y R0 (per unit length); the Newton stop is |b| < 1e-8. 'largest jump' is the largest "
             "over all increments of the run; before the facet stress of facet_stress.py it was ~1e-2.",
             PENALTY_NOTE, "",
             "| path | N | variant | target D | reached | increments checked | largest jump | largest converged |b| | wall s |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        reached = f"{r['D_reached']:.4f}" + ("" if r["failure"] is None else " (stopped)")
        lines.append(f"| {r['path']} | {r['N']} | {r['variant']} | {r['target']} | {reached} | {r['increments']} | "
                     f"{r['max_jump']:.1e} | {r['max_converged']:.1e} | {r['wall']:.0f} |")
    failures = [r for r in rows if r["failure"]]
    if failures:
        lines += ["", "Stopped runs (checked up to where they stopped):"]
        lines += [f"- {r['path']} {r['variant']}: {r['failure']}" for r in failures]
    return "\n".join(lines) + "\n"


def main():
    import sys

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", default=",".join(DEFAULT_CASES), help=f"comma-separated, of {list(PATHS)}")
    ap.add_argument("--variants", default=",".join(VARIANTS), help=f"comma-separated, of {list(VARIANTS)}")
    ap.add_argument("--mesh", default="0.05:0.25", help="mesh.size:mesh.contact_ratio (default: the tests' mesh)")
    ap.add_argument("--name", default="restart_residual")
    args = ap.parse_args()
    size, ratio = (float(v) for v in args.mesh.split(":"))
    mesh = {"size": size, "contact_ratio": ratio}
    rows = []
    for path_name in args.cases.split(","):
        for variant in args.variants.split(","):
            rows.append(check_run(path_name, variant, mesh))
            r = rows[-1]
            print(f"{path_name:12s} {variant:10s} D {r['D_reached']:.4f} incr {r['increments']:4d} "
                  f"jump {r['max_jump']:.1e} conv {r['max_converged']:.1e} {r['wall']:.0f} s", flush=True)
    text = table(rows, " ".join(sys.argv[1:]), mesh)
    target = Path(__file__).resolve().parent / "results" / f"{args.name}.md"
    atomic_write(target, text)
    print(text)


if __name__ == "__main__":
    main()
