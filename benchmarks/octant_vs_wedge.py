"""The octant against the 1/48 wedge on the hydrostatic path, and the closed-die octant
(issue 11: "the octant and the wedge agree to 0.5 % on the hydrostatic path; a closed-die
octant run reaches D = 0.80, and its axial stress exceeds the hydrostatic Sigma_m at equal D").

    .venv/bin/python benchmarks/octant_vs_wedge.py                 # all three runs
    .venv/bin/python benchmarks/octant_vs_wedge.py --report        # only the table, from out/

Three runs, each `compaction run` in its own process (so that its wall time and peak memory
are its own), resumable: a run whose history.h5 exists under --out is not repeated.

- the octant (three plates, rollers on x_i = 0), hydrostatic, to D = 0.80;
- the wedge x >= y >= z (one plate, sliding planes x = y and y = z), hydrostatic, to D = 0.85;
- the octant, closed-die (E1 = E2 = 0: the x3 plate alone moves), to D = 0.80.

Peak RSS is each run's own (os.wait4 on the child); "?" where it was not recorded.

Mesh: mesh.size 0.1, contact_ratio 0.15 on both cells, the middle rung of
benchmarks/results/sphere_ladder.md (within 1 % of the finest rung there at D = 0.60-0.80);
yield strain 1e-3, N = 0, LU; contact.gamma0 = 10, because the octant's penalty overlap at
gamma0 = 1 passes the default guard of 1e-3 R0 at D = 0.58 on this mesh. Reported: -Sigma_m
as window means over D +- 0.005 at D = 0.60, 0.70, 0.80; the octant / wedge difference in
those, in the means over D in [0.60, 0.70] and [0.70, 0.80] and in quartic fits of
-Sigma_m(D) (the forces saw by ~0.4 % rms as the contacts advance facet by facet, each cell
on its own mesh, so a single window mean carries that much noise); and the closed-die axial
stress -Sigma3 against the hydrostatic -Sigma_m. Writes benchmarks/results/octant_vs_wedge.md.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
RESULTS = HERE / "results"
sys.path.insert(0, str(HERE))
from sphere_ladder import _window  # noqa: E402  (the ladder's window mean, D +- 0.005)
DENSITIES = (0.60, 0.70, 0.80)

SCENE = """name = "{name}"
[array]
kind = "cubic-spheres"
[material]
yield_strain = 1e-3
[path]
name = "{path}"
target_density = {D}
[contact]
gamma0 = 10
[mesh]
cell = "{cell}"
size = 0.1
contact_ratio = 0.15
[output]
progress = false
"""

RUNS = {
    "octant-hydrostatic": dict(cell="octant", path="hydrostatic", D=0.80),
    "wedge-hydrostatic": dict(cell="wedge", path="hydrostatic", D=0.85),
    "octant-closed-die": dict(cell="octant", path="closed-die", D=0.80),
}


INTERVALS = ((0.60, 0.70), (0.70, 0.80))


def _interval_mean(h, lo, hi):
    m = (h["D"] >= lo) & (h["D"] <= hi)
    D, y = h["D"][m], -h["Sigma_m"][m]
    return float(np.trapezoid(y, D) / (D[-1] - D[0]))


def _smooth(h, deg=4, lo=0.57, hi=0.80):
    m = (h["D"] >= lo) & (h["D"] <= hi)
    return np.polyfit(h["D"][m], -h["Sigma_m"][m], deg), m


def _sawtooth(h):
    """rms of -Sigma_m about a quintic fit over D in [0.60, 0.80], relative."""
    p, m = _smooth(h, 5, 0.60, 0.80)
    return float(np.std(-h["Sigma_m"][m] / np.polyval(p, h["D"][m]) - 1))


def _fit_ratios(hist):
    po, _ = _smooth(hist["octant-hydrostatic"])
    pw, _ = _smooth(hist["wedge-hydrostatic"])
    return [(c, float(np.polyval(po, c) / np.polyval(pw, c) - 1)) for c in (0.60, 0.65, 0.70, 0.75, 0.80)]


def _run(name: str, out: Path) -> dict:
    d = out / name
    d.mkdir(parents=True, exist_ok=True)
    info = d / "run.txt"
    if (d / "history.h5").exists() and info.exists():
        return dict(line.split("=", 1) for line in info.read_text().split())
    (d / "scene.in.toml").write_text(SCENE.format(name=name, **RUNS[name]))
    cmd = [sys.executable, "-m", "compaction.cli", "run", str(d / "scene.in.toml"), "-o", str(d), "--no-progress"]
    load = os.getloadavg()[0]
    t = time.perf_counter()
    with open(d / "run.log", "w") as log:
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT,
                                env={**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"})
        # this child's own peak resident set (RUSAGE_CHILDREN would give the largest so far)
        _, status, usage = os.wait4(proc.pid, 0)
        proc.returncode = os.waitstatus_to_exitcode(status)
    wall = time.perf_counter() - t
    rss = usage.ru_maxrss / 1024**2
    print(name, (d / "run.log").read_text().strip()[-300:], flush=True)
    result = {"wall": f"{wall:.0f}", "rss": f"{rss:.2f}", "load": f"{load:.1f}"}
    if (d / "history.h5").exists():
        info.write_text("\n".join(f"{k}={v}" for k, v in result.items()) + "\n")
    return result


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=str(ROOT / "out" / "octant_vs_wedge"))
    ap.add_argument("--report", action="store_true")
    args = ap.parse_args()
    import h5py

    from compaction.observers.history import read_history
    from compaction.workshare import atomic_write

    out = Path(args.out)
    runs = {}
    for name in RUNS:
        info = out / name / "run.txt"
        if args.report:
            runs[name] = dict(line.split("=", 1) for line in info.read_text().split()) if info.exists() else None
        else:
            runs[name] = _run(name, out)
    hist, dofs = {}, {}
    for name in RUNS:
        f = out / name / "history.h5"
        if f.exists():
            hist[name] = read_history(f)
            with h5py.File(f) as h5:
                dofs[name] = int(h5.attrs["dofs"])
    lines = ["# Octant against wedge (hydrostatic) and the closed-die octant, cubic array of spheres", "",
             "Written by `benchmarks/octant_vs_wedge.py` (see its docstring): mesh.size 0.1, contact_ratio 0.15, "
             "yield strain 1e-3, N = 0, gamma0 = 10, LU, serial, on a shared two-core machine (load average "
             "at each start given). -Sigma_m and -Sigma3 are window means over D +- 0.005.", "",
             "| run | dofs | increments | Newton its / incr. | final D | wall s | peak RSS GB | load | " +
             " | ".join(f"D = {c:.2f}" for c in DENSITIES) + " |",
             "|---|---|---|---|---|---|---|---|" + "---|" * len(DENSITIES)]
    for name in RUNS:
        if name not in hist:
            lines.append(f"| {name} | not run |" + " |" * (6 + len(DENSITIES)))
            continue
        h, r = hist[name], runs[name] or {}
        key = "Sigma3" if "closed-die" in name else "Sigma_m"
        vals = [_window(h["D"], -h[key], c) for c in DENSITIES]
        lines.append(f"| {name} (-{key}) | {dofs[name]} | {len(h['D'])} | {np.mean(h['newton_iterations']):.1f} | "
                     f"{h['D'][-1]:.4f} | {r.get('wall', '')} | "
                     f"{r.get('rss', '?')} | {r.get('load', '')} | " + " | ".join(f"{v:.4f}" for v in vals) + " |")
    lines.append("")
    if "octant-hydrostatic" in hist and "wedge-hydrostatic" in hist:
        o = [_window(hist["octant-hydrostatic"]["D"], -hist["octant-hydrostatic"]["Sigma_m"], c) for c in DENSITIES]
        w = [_window(hist["wedge-hydrostatic"]["D"], -hist["wedge-hydrostatic"]["Sigma_m"], c) for c in DENSITIES]
        lines.append("Octant / wedge - 1 in the window means of -Sigma_m: " +
                     ", ".join(f"{a / b - 1:+.2%} at D = {c:.2f}" for a, b, c in zip(o, w, DENSITIES)) +
                     f" (each curve saws by {_sawtooth(hist['octant-hydrostatic']):.2%} and "
                     f"{_sawtooth(hist['wedge-hydrostatic']):.2%} rms about a smooth fit, so a window mean "
                     "carries that much noise; at D = 0.80 the octant's window is one-sided).")
        means = [_interval_mean(hist[n], lo, hi) for lo, hi in INTERVALS for n in ("octant-hydrostatic", "wedge-hydrostatic")]
        lines.append("Octant / wedge - 1 in the mean of -Sigma_m over D (trapezoid rule, which averages the sawtooth out): " +
                     ", ".join(f"{means[2 * i] / means[2 * i + 1] - 1:+.2%} over [{lo:.2f}, {hi:.2f}]"
                               for i, (lo, hi) in enumerate(INTERVALS)) + "; in quartic fits of -Sigma_m(D) over "
                     "[0.57, 0.80]: " + ", ".join(f"{r:+.2%} at D = {c:.2f}" for c, r in _fit_ratios(hist)) + ".")
        h = hist["octant-hydrostatic"]
        spread = np.max(np.abs(np.vstack([h["F1"], h["F2"], h["F3"]]) / np.mean([h["F1"], h["F2"], h["F3"]], axis=0) - 1),
                        axis=0)
        late = h["D"] >= 0.6
        lines.append(f"The octant's three plate forces spread by at most {spread[late].max():.2%} about their mean "
                     "for D >= 0.60 (the mesh is not symmetric).")
    if "octant-closed-die" in hist and "wedge-hydrostatic" in hist:
        c = [_window(hist["octant-closed-die"]["D"], -hist["octant-closed-die"]["Sigma3"], d) for d in DENSITIES]
        w = [_window(hist["wedge-hydrostatic"]["D"], -hist["wedge-hydrostatic"]["Sigma_m"], d) for d in DENSITIES]
        lines.append("Closed-die axial -Sigma3 / hydrostatic -Sigma_m (wedge): " +
                     ", ".join(f"{a / b:.2f} at D = {d:.2f}" for a, b, d in zip(c, w, DENSITIES)) + ".")
    text = "\n".join(lines) + "\n"
    RESULTS.mkdir(exist_ok=True)
    atomic_write(RESULTS / "octant_vs_wedge.md", text)
    print(text)


if __name__ == "__main__":
    main()
