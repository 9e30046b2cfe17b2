"""Where an increment's Newton iterations go: a trace of every residual SNES evaluates.

    .venv/bin/python benchmarks/newton_trace.py --D 0.80 --from 0.79
    .venv/bin/python benchmarks/newton_trace.py --D 0.80 --from 0.79 --set solver.linesearch=basic

Runs a scene (the default one, with --set edits) to --D and, for every increment that ends
at D >= --from, prints per Newton iteration the residual norm and, at the iterate, the
number of plastic collocation points (dp > 0) and how many changed state since the last
iterate, and the contact length on plate 1 (the facet measure under positive pressure).
Below it, every residual evaluation of the increment (line-search trials included) as
norm/contact length/plastic points, so a rejected full step shows which state it flipped.
A diagnostic, not a benchmark: it writes nothing but its output.

What it showed on the default scene (2026-12-18, D = 0.785-0.80, benchmarks/README.md):
increments of 20-30 iterations with plateaus of a dozen iterations at a constant residual
(1.6e-2 sigma_Y R0) in which neither the plastic set nor the contact set changes at the
iterates; each full Newton step flips 1-5 plastic points and raises the residual (2.3e-2),
so the backtracking line search takes steps of 1/8 and the residual creeps down.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--D", type=float, default=0.80, help="target density")
    ap.add_argument("--from", dest="show_from", type=float, default=0.79, help="trace increments from this D on")
    ap.add_argument("--set", action="append", default=[], help="scene edit field=value (repeatable)")
    args = ap.parse_args()

    from compaction.compat import dolfinx
    from compaction.scene import Scene, edit
    from compaction.simulation import UnitCell, advance, step_control

    edits = {"path.target_density": args.D, "output.progress": False}
    for item in args.set:
        key, value = item.split("=", 1)
        try:
            value = float(value)
        except ValueError:
            pass
        edits[key] = value
    cell = UnitCell(edit(Scene(), edits))
    problem, solver = cell.problem, cell.solver
    path, t_end = cell.compaction_path()

    def plastic():
        return problem.collocation.evaluate(problem._commit)[..., -1].ravel() > 0

    iterates, evaluations = [], []
    residual = solver._residual

    def traced_residual(snes, x, b):
        residual(snes, x, b)
        width = dolfinx.fem.assemble_scalar(problem._width_forms[0])
        evaluations.append((b.norm(), width, int(plastic().sum())))

    solver.snes.setFunction(traced_residual, solver.b)
    solver.snes.setMonitor(lambda snes, it, norm: iterates.append((it, norm, plastic(), evaluations[-1][1])))

    def on_increment(inc):
        row = cell.measure(path, inc.t)
        if row["D"] >= args.show_from:
            print(f"--- increment {inc.number}: D = {row['D']:.5f}, step {inc.step:.3g}, "
                  f"{inc.result.iterations} iterations, {inc.cutbacks} cut-backs")
            previous = None
            for it, norm, pl, width in iterates:
                if it == 0:
                    previous = None
                flips = "" if previous is None else f" flipped {int(np.sum(pl != previous)):4d}"
                print(f"  it {it:2d} |r| = {norm:.2e}  plastic {int(pl.sum()):5d}{flips}  contact length {width:.5f}")
                previous = pl
            print("  evaluations (|r|/contact length/plastic): "
                  + " ".join(f"{n:.1e}/{w:.4f}/{p}" for n, w, p in evaluations))
        iterates.clear()
        evaluations.clear()

    advance(cell, path, t_end, step_control(cell.scene), on_increment)


if __name__ == "__main__":
    main()
