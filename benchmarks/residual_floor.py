"""Where Newton's residual stops falling: the round-off floor of the force residual.

    .venv/bin/python benchmarks/residual_floor.py                      # hydrostatic N = 0.3, mesh 0.0125, D = 0.905
    .venv/bin/python benchmarks/residual_floor.py --N 0 --mesh-size 0.025 --D 0.90

Runs the scene (default settings but for --N, --mesh-size, --D) to --D, then solves one
more increment of --step with the Newton tolerances set out of reach (absolute 1e-13,
relative 1e-20, at most 40 iterations) and prints the residual norm (sigma_Y R0) of every
iteration. The norms fall quadratically to the floor that round-off in assembling the
residual leaves, and stay there until the line search gives up. A force tolerance
(solver.force_tolerance) below that floor cannot be met: the increment fails, the step
is cut, and the run crawls. A diagnostic, not a benchmark: it writes nothing.

What it showed (2026-12-22; benchmarks/README.md, accuracy_vs_time.py's
REFERENCE_BY_CASE): hydrostatic N = 0.3, mesh 0.0125, D = 0.905 (Sigma_m = -8.2 sigma_Y),
a floor of 7.0e-10 sigma_Y R0, reached after 10 iterations. A tolerance of 1e-9 lies
just above it: the reference run at 1e-9 stalled at D = 0.9066. On the default mesh at the
same D: 5.4e-10 (N = 0.3) and 7.7e-10 (N = 0, Sigma_m = -1.04 sigma_Y): the floor does
not follow the stresses. The default tolerance, 1e-8, is 13-19x above it.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--N", type=float, default=0.3, help="hardening exponent")
    ap.add_argument("--mesh-size", type=float, default=0.0125, help="surface element size (R0)")
    ap.add_argument("--D", type=float, default=0.905, help="density the run goes to before the probe increment")
    ap.add_argument("--step", type=float, default=2.5e-4, help="the probe increment in the path parameter")
    args = ap.parse_args()

    from compaction.scene import Scene, edit
    from compaction.simulation import UnitCell, advance, step_control

    scene = edit(Scene(), {"material.N": args.N, "mesh.size": args.mesh_size, "path.target_density": args.D,
                           "output.progress": False})
    cell = UnitCell(scene)
    path, t_end = cell.compaction_path()
    t0 = time.perf_counter()
    t = advance(cell, path, t_end, step_control(scene))
    row = cell.measure(path, t)
    print(f"at D = {path.density(t):.4f} (Sigma_m = {row['Sigma_m']:.3f} sigma_Y) after {time.perf_counter() - t0:.1f} s",
          flush=True)
    cell.move_plates(path, t + args.step)
    cell.solver.snes.setTolerances(atol=1e-13, rtol=1e-20, max_it=40)
    result = cell.solver.solve()
    norms = result.residual_norms
    print(f"one increment of {args.step:g}: {result.reason_name} after {result.iterations} iterations")
    print("residual norms (sigma_Y R0): " + " ".join(f"{n:.3e}" for n in norms))
    print(f"floor (smallest norm reached): {min(norms):.2e}")
    cell.destroy()


if __name__ == "__main__":
    main()
