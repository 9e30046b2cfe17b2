"""The isolated-contact pressure of a sphere flattened by a rigid plate, against the mesh at
the contact and the yield strain (issue 11: "2.6-3.0 sigma_Y ... a fully plastic sphere on a
flat").

    .venv/bin/python benchmarks/sphere_contact_pressure.py
    .venv/bin/python benchmarks/sphere_contact_pressure.py --ladder 0.15:0.15,0.1:0.15 --yield-strains 1e-4

The 1/48 wedge, hydrostatic, N = 0, to D = 0.56 (contact radius a ~ 0.22 R0), for each
mesh (mesh.size:mesh.contact_ratio; the contact elements are size x ratio) and yield strain.
The penalty's stiffness (contact.gamma0) is 1 except in the extra cases of --stiff-penalty
(gamma0 = 10), which show what a stiffer penalty does to the facet-quadrature area.
Reported: the mean over the increments with 0.05 <= a1 / R0 <= 0.15 of the two pressure
estimates of the history, p1 = F1 / A1 (A1 from the facet quadrature points under positive
pressure) and p1_nodes = F1 / (pi a1_nodes^2 / 4) (the radius read off the surface nodes,
``observers.measures3d.contact_radius``), with the range of p1_nodes over those increments
(it saws as the contact advances node by node), the largest penetration, and -Sigma_m at the end.

The reference values: Ishlinsky's 2.84 sigma_Y for a flat circular punch on a rigid-
perfectly-plastic half-space (Johnson, Contact Mechanics, 1985, Sec. 6.2) and Tabor's
~3 sigma_Y for fully plastic indentation (Johnson 1985, Sec. 6.4). Writes
benchmarks/results/sphere_contact_pressure.md (atomically) and prints it.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))
RESULTS = HERE / "results"
WINDOW = (0.05, 0.15)


def case(size: float, ratio: float, yield_strain: float, gamma0: float, out: Path) -> dict:
    from compaction.observers.history import read_history
    from compaction.scene import Scene, edit
    from compaction.simulation import run

    scene = edit(Scene(), {"array.kind": "cubic-spheres", "material.yield_strain": yield_strain,
                           "path.target_density": 0.56, "mesh.size": size, "mesh.contact_ratio": ratio,
                           "contact.gamma0": gamma0, "output.progress": False})
    t0 = time.perf_counter()
    summary = run(scene, out)
    wall = time.perf_counter() - t0
    if not summary.complete:
        return {"failure": str(summary.failure), "wall": wall}
    h = read_history(out / "history.h5")
    w = (h["a1"] >= WINDOW[0]) & (h["a1"] <= WINDOW[1])
    return {"h": size * ratio, "n": int(w.sum()), "p": float(h["p1"][w].mean()),
            "p_nodes": float(h["p1_nodes"][w].mean()), "p_nodes_min": float(h["p1_nodes"][w].min()),
            "p_nodes_max": float(h["p1_nodes"][w].max()), "penetration": float(h["max_penetration"][w].max()),
            "Sigma_m_end": float(-h["Sigma_m"][-1]),
            "wall": wall}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ladder", default="0.15:0.15,0.1:0.15,0.07:0.15")
    ap.add_argument("--yield-strains", default="1e-3,1e-4")
    ap.add_argument("--stiff-penalty", default="1e-3:0.15:0.15",
                    help="yield_strain:size:ratio cases run again at gamma0 = 10 (the penalty's effect on A1)")
    ap.add_argument("--out", default=str(RESULTS / "sphere_contact_pressure.md"))
    args = ap.parse_args()
    from compaction.compat import software_versions
    from compaction.workshare import atomic_write

    lines = ["# Isolated-contact pressure of the sphere, wedge, hydrostatic", "",
             "Written by `benchmarks/sphere_contact_pressure.py` (see its docstring). Means over the increments "
             f"with {WINDOW[0]} <= a1 / R0 <= {WINDOW[1]}; N = 0, nu = 0.3, serial. References: "
             "Ishlinsky 2.84, Tabor ~3 sigma_Y.", "",
             "| yield strain | gamma0 | size:ratio | contact elements / R0 | increments in window | p1 = F1/A1 | "
             "p1_nodes | p1_nodes range | largest penetration / R0 | -Sigma_m at D = 0.56 | wall s |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    with tempfile.TemporaryDirectory() as tmp:
        cases = [(float(ey), item, 1.0) for ey in args.yield_strains.split(",") for item in args.ladder.split(",")]
        cases += [(float(c.split(":")[0]), ":".join(c.split(":")[1:]), 10.0)
                  for c in args.stiff_penalty.split(",") if c]
        for ey, item, gamma0 in cases:
            size, ratio = (float(v) for v in item.split(":"))
            r = case(size, ratio, ey, gamma0, Path(tmp) / f"{ey}_{size}_{ratio}_{gamma0}")
            if "failure" in r:
                lines.append(f"| {ey:g} | {gamma0:g} | {item} | | failed: {r['failure'][:80]} | | | | | | {r['wall']:.0f} |")
            else:
                lines.append(f"| {ey:g} | {gamma0:g} | {item} | {r['h']:.4g} | {r['n']} | {r['p']:.3f} | "
                             f"{r['p_nodes']:.3f} | {r['p_nodes_min']:.2f}-{r['p_nodes_max']:.2f} | "
                             f"{r['penetration']:.1e} | {r['Sigma_m_end']:.4f} | {r['wall']:.0f} |")
            print(lines[-1], flush=True)
    v = software_versions()
    lines += ["", f"Machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} at the end; "
              + ", ".join(f"{k} {val}" for k, val in v.items()) + "."]
    text = "\n".join(lines) + "\n"
    atomic_write(Path(args.out), text)
    print(text)


if __name__ == "__main__":
    main()
