"""What one LU factorisation of the Jacobian costs, by sparse solver and MUMPS option.

    .venv/bin/python benchmarks/lu_options.py                  # default scene at D = 0.80
    .venv/bin/python benchmarks/lu_options.py --D 0.90 --repeat 40
    .venv/bin/python benchmarks/lu_options.py --mesh-size 0.0125 --repeat 10   # -> lu_options_size0.0125.md

Runs the default scene (or a scene file) to D, assembles the Jacobian of the next
increment's first Newton iterate, and times the numeric factorisation (the symbolic one
done once before, as in Newton) for each variant: the median over ``--repeat``
refactorisations of the same matrix. Each variant's solution of one random right-hand
side is compared with the first variant's (the code's default), so that a faster option
that factors less accurately shows. Variants whose package this PETSc lacks are listed
as such. Writes benchmarks/results/lu_options.md (lu_options_size<h>.md with --mesh-size;
atomically) and prints it.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

#: (label, solver package, PETSc options under the variant's prefix)
VARIANTS = [
    ("MUMPS, the code's default", "mumps", {}),
    ("MUMPS, scaling on (ICNTL(8) = 77, MUMPS's default)", "mumps", {"mat_mumps_icntl_8": 77}),
    ("MUMPS, no column permutation (ICNTL(6) = 0)", "mumps", {"mat_mumps_icntl_6": 0}),
    ("MUMPS, no pivoting threshold (CNTL(1) = 0)", "mumps", {"mat_mumps_cntl_1": 0.0}),
    ("MUMPS, AMD ordering (ICNTL(7) = 0)", "mumps", {"mat_mumps_icntl_7": 0}),
    ("MUMPS, AMF ordering (ICNTL(7) = 2)", "mumps", {"mat_mumps_icntl_7": 2}),
    ("MUMPS, SCOTCH ordering (ICNTL(7) = 3)", "mumps", {"mat_mumps_icntl_7": 3}),
    ("MUMPS, QAMD ordering (ICNTL(7) = 6)", "mumps", {"mat_mumps_icntl_7": 6}),
    ("MUMPS, block low-rank fronts (ICNTL(35) = 2, CNTL(7) = 1e-9)", "mumps",
     {"mat_mumps_icntl_35": 2, "mat_mumps_cntl_7": 1e-9}),
    ("PETSc's own LU, nested dissection", "petsc", {"pc_factor_mat_ordering_type": "nd"}),
    ("SuperLU_dist", "superlu_dist", {}),
    ("SuperLU", "superlu", {}),
    ("UMFPACK", "umfpack", {}),
    ("KLU", "klu", {}),
]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene", nargs="?", help="scene TOML (default: the built-in default scene)")
    ap.add_argument("--D", type=float, default=0.80)
    ap.add_argument("--repeat", type=int, default=30)
    ap.add_argument("--mesh-size", type=float, help="mesh.size (element size on the free surface / R0)")
    ap.add_argument("--out", default=str(HERE / "results"))
    args = ap.parse_args()

    import numpy as np

    from compaction.compat import PETSc, software_versions
    from compaction.scene import Scene, edit, load_scene
    from compaction.simulation import UnitCell, advance, step_control
    from compaction.solver.newton import DEFAULT_OPTIONS
    from compaction.strain_path import compaction_path

    edits = {"output.progress": False, "path.target_density": args.D}
    if args.mesh_size is not None:
        edits["mesh.size"] = args.mesh_size
    scene = edit(load_scene(args.scene) if args.scene else Scene(), edits)
    cell = UnitCell(scene)
    path, t_end = compaction_path(scene)
    advance(cell, path, t_end, step_control(scene))
    cell.move_plates(path, t_end + 1e-4)
    s = cell.solver
    x = s.x.duplicate()
    x.set(0.0)
    s._jacobian(None, x, s.A, s.A)
    A = s.A
    b = s.b.duplicate()
    b.setRandom()
    defaults = {k: v for k, v in DEFAULT_OPTIONS.items() if k.startswith("mat_mumps")}

    rows, reference = [], None
    for i, (label, package, opts) in enumerate(VARIANTS):
        prefix = f"lu{i}_"
        db = PETSc.Options()
        given = {**(defaults if package == "mumps" else {}), **opts}
        for k, v in given.items():
            db[prefix + k] = v
        ksp = PETSc.KSP().create(A.getComm())
        ksp.setOptionsPrefix(prefix)
        ksp.setType("preonly")
        pc = ksp.getPC()
        pc.setType("lu")
        pc.setFactorSolverType(package)
        ksp.setFromOptions()
        ksp.setOperators(A)
        try:
            ksp.setUp()
        except PETSc.Error:
            rows.append((label, None, None))
            ksp.destroy()
            continue
        y = b.duplicate()
        times = []
        for _ in range(args.repeat):
            A.assemble()  # the matrix's state moves on, so the next set-up refactors
            t0 = time.perf_counter()
            ksp.setOperators(A)
            pc.setUp()
            times.append(time.perf_counter() - t0)
        ksp.solve(b, y)
        if reference is None:
            reference = y.copy()
        err = float(np.abs(y.array - reference.array).max() / np.abs(reference.array).max())
        rows.append((label, 1e3 * statistics.median(times), err))
        ksp.destroy()
        for k in given:
            del db[prefix + k]

    versions = software_versions()
    n = A.getSize()[0]
    lines = [f"# LU factorisation of the Jacobian ({time.strftime('%Y-%m-%d')})", "",
             f"Scene: {scene.name}, mesh.size {scene.mesh.size:g}, at D = {args.D} (the next increment's "
             f"first iterate), {n} unknowns, "
             f"{int(A.getInfo()['nz_used'])} nonzeros; {os.uname().nodename}, {os.cpu_count()} cores, "
             f"load average {os.getloadavg()[0]:.1f} at the end; dolfinx {versions['dolfinx']}, "
             f"PETSc {versions['petsc']}. Median of {args.repeat} numeric factorisations each; the "
             "solution of one random right-hand side against the first row's.", "",
             "| variant | numeric factorisation ms | ratio to the first row | solution's difference |",
             "|---|---|---|---|"]
    first = rows[0][1]
    for label, ms, err in rows:
        if ms is None:
            lines.append(f"| {label} | not in this PETSc | | |")
        else:
            lines.append(f"| {label} | {ms:.2f} | {ms / first:.2f} | {err:.1e} |")
    text = "\n".join(lines) + "\n"
    from compaction.workshare import atomic_write

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    name = "lu_options.md" if args.mesh_size is None else f"lu_options_size{args.mesh_size:g}.md"
    atomic_write(out / name, text)
    print(text)


if __name__ == "__main__":
    main()
