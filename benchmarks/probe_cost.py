"""What a yield surface costs: `compaction probe --D 0.85` (default mesh) against a baseline.

    .venv/bin/python benchmarks/probe_cost.py                        # -> results/probe_cost_D0.85.md
    .venv/bin/python benchmarks/probe_cost.py --rounds 2 --baseline cc39dfc
    .venv/bin/python benchmarks/probe_cost.py --previous cf63ce7     # also an earlier main: a change's before/after
    .venv/bin/python benchmarks/probe_cost.py --ranks 2              # every run on 2 MPI ranks -> ..._np2.md

The speed issue's yield-surface criterion, measured: the hydrostatic Stage I surface of
the default scene's precompact at D = 0.85 (17 default angles), each variant a whole
process, run in turn (this code, this code with ``--no-mirror``, the baseline commit in
a git worktree; ``--rounds`` times), so that the ratios are taken within a round;
``--previous COMMIT`` adds that commit as one more variant (before and after a change);
``--ranks K`` runs every variant under ``mpiexec -n K``, each code sharing the ranks out as
it does (this code: the precompaction once on all of them, then the probes one per rank;
cc39dfc: every probe on all ranks), into ``probe_cost_D<D>_npK.md``. For
each run it records the wall time, and from the run's yield_surface.h5 where the time went
(precompaction, unloading, the probes that ran), how many probes ran and their Newton
iterations (deterministic, unlike the times); it also gives
the largest difference of each variant's yield points from the baseline's, over the
loading stress |Sigma_L|. Writes benchmarks/results/probe_cost_D<D>.md atomically and
prints it. Run it alone on the machine: the table records the load average around each run.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(HERE))

from accuracy_vs_time import worktree  # noqa: E402


def launcher(ranks: int) -> list[str]:
    """The command prefix for ``ranks`` MPI ranks: none for 1, else the mpiexec beside this
    Python (the pip route's MPICH wheel puts it in the venv) or on the PATH."""
    if ranks == 1:
        return []
    mpiexec = shutil.which("mpiexec", path=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
    if mpiexec is None:
        raise SystemExit("--ranks > 1 needs an mpiexec beside this Python or on the PATH")
    return [mpiexec, "-n", str(ranks)]


def run(tree: Path, args: list[str], out: Path, log: Path, ranks: int = 1) -> dict:
    """One ``compaction probe`` of ``tree``'s code in its own process (cwd = tree, so
    ``python -m compaction.cli`` imports that tree's package), on ``ranks`` MPI ranks."""
    env = dict(os.environ, PYTHONPATH=str(tree), OMP_NUM_THREADS="1")
    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    with open(log, "w") as fh:
        rc = subprocess.run([*launcher(ranks), sys.executable, "-m", "compaction.cli", "probe", *args, "--no-progress",
                             "-o", str(out)], cwd=tree, env=env, stdout=fh, stderr=subprocess.STDOUT).returncode
    wall = time.perf_counter() - t0
    return {"rc": rc, "wall": wall, "load": (load0, os.getloadavg()[0]), "out": out, **stages(out)}


def stages(out: Path) -> dict:
    """Where the time went, from the file (attributes every version of the file has)."""
    import h5py

    path = out / "yield_surface.h5"
    if not path.exists():
        return {}
    with h5py.File(path, "r") as h5:
        probes = list(h5["probes"].values())
        ran = [g for g in probes if not np.isfinite(g.attrs.get("mirror_of", np.nan))]
        return {"precompact": float(h5["precompact"].attrs["wall_time"]), "unload": float(h5["unload"].attrs["wall_time"]),
                "probes_wall": sum(float(g.attrs["wall_time"]) for g in ran), "probes": len(probes), "ran": len(ran),
                "probes_its": int(sum(g["newton_iterations"][...].sum() for g in ran)),
                "points": {float(g.attrs["psi"]): (float(g.attrs["yield_Sigma1"]), float(g.attrs["yield_Sigma2"]))
                           for g in probes},
                "scale": float(np.hypot(*h5["unload"]["Sigma_loaded"][...]))}


def difference(a: dict, b: dict) -> float:
    """Largest |yield point a - yield point b| over the shared angles, over |Sigma_L|."""
    if not a.get("points") or not b.get("points"):
        return float("nan")
    d = [np.hypot(*np.subtract(a["points"][psi], b["points"][psi])) for psi in a["points"] if psi in b["points"]]
    return float(np.nanmax(d)) / b["scale"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--D", type=float, default=0.85, help="precompaction density (default 0.85)")
    ap.add_argument("--baseline", default="cc39dfc", help="commit of the baseline ('' for none)")
    ap.add_argument("--rounds", type=int, default=1, help="rounds of the variants in turn (default 1)")
    ap.add_argument("--previous", default="", help="an earlier commit to run as one more variant (default none)")
    ap.add_argument("--ranks", type=int, default=1, help="MPI ranks of every run (default 1: serial); each "
                    "code shares them out its own way (this code: the probes in groups of one rank)")
    ap.add_argument("--work", default=None, help="directory for the runs (default: a temporary one)")
    ap.add_argument("--out", default=None, help="table (default benchmarks/results/probe_cost_D<D>.md)")
    args = ap.parse_args(argv)
    if args.ranks < 1:
        ap.error(f"--ranks = {args.ranks} is outside the allowed range: >= 1")
    work = Path(args.work or tempfile.mkdtemp(prefix="probe_cost-"))
    work.mkdir(parents=True, exist_ok=True)
    common = ["--D", str(args.D)]
    variants = {"this code": (ROOT, common), "this code, --no-mirror": (ROOT, common + ["--no-mirror"])}
    if args.previous:
        variants[f"previous {args.previous}"] = (worktree(args.previous), common)
    if args.baseline:
        variants[f"baseline {args.baseline}"] = (worktree(args.baseline), common)
    runs = {name: [] for name in variants}
    for k in range(args.rounds):
        for name, (tree, cli) in variants.items():
            tag = f"{k}-" + "".join(c if c.isalnum() else "_" for c in name)
            r = run(tree, cli, work / tag, work / f"{tag}.log", args.ranks)
            print(f"round {k + 1}, {name}: exit {r['rc']}, {r['wall']:.1f} s", flush=True)
            runs[name].append(r)
    base = runs.get(f"baseline {args.baseline}") if args.baseline else None
    ref = base[0] if base else runs["this code, --no-mirror"][0]

    from compaction.compat import software_versions

    v = software_versions()
    how = ("process (serial)" if args.ranks == 1 else
           f"run on {args.ranks} MPI ranks (the probes' wall time: their own times summed)")
    launch = "" if args.ranks == 1 else f"mpiexec -n {args.ranks} "
    lines = [f"# Yield-surface cost: `{launch}compaction probe --D {args.D}`, default mesh", "",
             f"{time.strftime('%Y-%m-%d %H:%M')}, {os.uname().nodename}, {os.cpu_count()} cores; dolfinx "
             f"{v['dolfinx']}, PETSc {v['petsc']}. Each variant a whole {how}, the variants in turn, "
             f"{args.rounds} round(s); wall time: the median over the rounds. Ratio: wall time over the "
             f"{'baseline' if base else 'no-mirror run'}'s in the same round (median). Stages from the run's "
             "yield_surface.h5. Yield points: the largest distance from the "
             f"{'baseline' if base else 'no-mirror run'}'s, over the magnitude of Sigma_L.", "",
             "| variant | wall s | ratio | precompaction s | unloading s | probes run | probes' wall s | "
             "probes' Newton iterations | load before -> after | yield points from reference | exit |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, rs in runs.items():
        wall = statistics.median(r["wall"] for r in rs)
        refs = base if base else runs["this code, --no-mirror"]
        ratio = statistics.median(r["wall"] / q["wall"] for r, q in zip(rs, refs))
        r = rs[0]
        stage = (f"{statistics.median(x['precompact'] for x in rs):.1f} | {statistics.median(x['unload'] for x in rs):.1f}"
                 f" | {r['ran']} of {r['probes']} | {statistics.median(x['probes_wall'] for x in rs):.1f}"
                 f" | {r['probes_its']}" if "precompact" in r else "- | - | - | - | -")
        loads = ", ".join(f"{x['load'][0]:.1f} -> {x['load'][1]:.1f}" for x in rs)
        lines.append(f"| {name} | {wall:.1f} | {ratio:.2f} | {stage} | {loads} | {difference(r, ref):.1e} | "
                     f"{', '.join(str(x['rc']) for x in rs)} |")
    text = "\n".join(lines) + "\n"
    from compaction.workshare import atomic_write

    ranks = "" if args.ranks == 1 else f"_np{args.ranks}"
    out = Path(args.out) if args.out else HERE / "results" / f"probe_cost_D{args.D:g}{ranks}.md"
    atomic_write(out, text)
    print(text)
    return 0 if all(r["rc"] == 0 for rs in runs.values() for r in rs) else 1


if __name__ == "__main__":
    raise SystemExit(main())
