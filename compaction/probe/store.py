"""The yield-surface file: ``yield_surface.h5`` and ``yield_points.csv`` (no FE imports).

Written atomically with the observers' ``ResultFile``: ``yield_surface.partial.h5`` while
the probes run (flushed after each stage, so an interrupted job shows what it did), renamed
to ``yield_surface.h5`` when the precompaction and the unloading succeeded, or kept as
``yield_surface.failed.h5`` with the reason when they did not. Layout:

    /precompact              the loading history, one row per increment
    /unload                  loaded and unloaded plate positions and stresses, secant stiffness
    /probes/psi=+045.000     each probe's history (row 0: the unloaded state) and its result;
                             attribute mirror_of: the probe it is the mirror image of, or nan
                             (run itself; ``procedure.mirrored_probe``)
    /yield_points            one row per probe (``POINT_COLUMNS``), as in yield_points.csv
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from compaction.observers.history import ResultFile, write_csv

STEM = "yield_surface"
POINT_COLUMNS = ("psi", "done", "Sigma1", "Sigma2", "t_yield", "Sigma1_low", "Sigma2_low",
                 "Sigma1_high", "Sigma2_high", "sensitivity", "contact1_open",
                 "contact2_open", "elastic_tangent", "increments", "wall_time", "mirror_of")


def group_name(psi: float) -> str:
    return f"psi={psi:+08.3f}"


def _point(p):
    return (p.Sigma1, p.Sigma2) if p is not None else (math.nan, math.nan)


def points_table(probes) -> dict[str, np.ndarray]:
    """Yield points of ``probes`` (``ProbeResult``s) as columns, nan for failed probes."""
    cols = {k: [] for k in POINT_COLUMNS}
    for p in probes:
        y = p.yield_point if p.status == "done" else None
        cols["psi"].append(p.psi)
        cols["done"].append(1.0 if p.status == "done" else 0.0)
        s1, s2 = _point(y)
        cols["Sigma1"].append(s1)
        cols["Sigma2"].append(s2)
        cols["t_yield"].append(y.t if y else math.nan)
        lo, hi = _point(p.low if y else None), _point(p.high if y else None)
        cols["Sigma1_low"].append(lo[0])
        cols["Sigma2_low"].append(lo[1])
        cols["Sigma1_high"].append(hi[0])
        cols["Sigma2_high"].append(hi[1])
        cols["sensitivity"].append(p.sensitivity if y else math.nan)
        o1, o2 = p.contact_open
        cols["contact1_open"].append(float(o1))
        cols["contact2_open"].append(float(o2))
        cols["elastic_tangent"].append(p.elastic_tangent)
        cols["increments"].append(float(p.increments))
        cols["wall_time"].append(p.wall_time)
        cols["mirror_of"].append(math.nan if p.mirror_of is None else p.mirror_of)
    return {k: np.array(v, dtype=float) for k, v in cols.items()}


class SurfaceStore:
    """The yield-surface file of one probing job, written as it goes (collective)."""

    def __init__(self, out: Path, comm, attrs: dict):
        self.out = Path(out)
        self.csv = self.out / "yield_points.csv"
        self._file = ResultFile(self.out, STEM, comm, attrs, stale=(self.csv,))
        self._file.set_attrs(complete=False)

    def precompact(self, rows: list[dict], attrs: dict) -> None:
        cols = {k: [r[k] for r in rows] for k in rows[0]} if rows else {}
        self._file.group("precompact", cols, attrs)

    def unload(self, un) -> None:
        self._file.group("unload", {"b_loaded": un.b_loaded, "Sigma_loaded": un.Sigma_loaded, "b": un.b,
                                    "Sigma": un.Sigma, "stiffness": un.stiffness.reshape(-1)},
                         {"trials": un.trials, "wall_time": un.wall_time})

    def probe(self, p) -> None:
        y = p.yield_point
        self._file.group(f"probes/{group_name(p.psi)}", p.history, {
            "psi": p.psi, "status": p.status, "reason": p.reason or "",
            "yield_Sigma1": y.Sigma1 if y else math.nan, "yield_Sigma2": y.Sigma2 if y else math.nan,
            "yield_index": y.index if y else -1, "elastic_tangent": p.elastic_tangent,
            "sensitivity": p.sensitivity, "wall_time": p.wall_time,
            "mirror_of": math.nan if p.mirror_of is None else p.mirror_of})

    def finish(self, result) -> Path:
        """The yield points, the outcome, the rename (and the CSV of a complete job)."""
        table = points_table(result.probes)
        self._file.group("yield_points", table, {"tangent_fraction": result.settings.tangent_fraction})
        self._file.set_attrs(complete=result.complete, failure=result.failure or "", wall_time=result.wall_time,
                             failed_probes=json.dumps([p.psi for p in result.probes if p.status != "done"]))
        csv = None if result.failure is not None else (lambda: write_csv(self.csv, table))
        # a failed precompaction or unloading is the file's failure; failed probes are not
        return self._file.finish(result.failure, after_close=csv)


def read_yield_surface(path: str | Path) -> dict:
    """The file's contents: {'attrs', 'precompact', 'unload', 'yield_points', 'probes': {psi: {...}}}."""
    import h5py

    def group(g):
        d = {k: g[k][...] for k in g.keys() if not hasattr(g[k], "keys")}
        d["attrs"] = dict(g.attrs)
        return d

    with h5py.File(path, "r") as h5:
        out = {"attrs": dict(h5.attrs)}
        for name in ("precompact", "unload", "yield_points"):
            if name in h5:
                out[name] = group(h5[name])
        out["probes"] = {float(g.attrs["psi"]): group(g) for g in h5["probes"].values()} if "probes" in h5 else {}
    return out
