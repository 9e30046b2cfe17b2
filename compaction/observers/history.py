"""The per-increment history of a run, in HDF5 (h5py) with a CSV copy.

Written atomically: rows go to ``history.partial.h5`` as they are computed (flushed each
increment, so a killed run still shows what it did), and only a run that reached its
target renames it to ``history.h5`` and writes ``history.csv``. A run that stopped on a
solver failure keeps its rows as ``history.failed.h5`` with the reason as an attribute.
Nothing named ``history.h5`` ever exists for a run that did not finish.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

COLUMNS = (
    ("increment", "converged increment number"),
    ("lam", "path parameter: E1 = -lam sin(psi), E2 = -lam cos(psi)"),
    ("E1", "macroscopic log strain, Eq. 2"),
    ("E2", "macroscopic log strain, Eq. 3"),
    ("b1", "half spacing along x1 (plate position), R0 exp(E1)"),
    ("b2", "half spacing along x2 (plate position), R0 exp(E2)"),
    ("D", "relative density from the strains, Eq. 4"),
    ("D_area", "relative density from the deformed mesh area"),
    ("a1", "contact half-width on the plate normal to x1: length of deformed surface with positive contact pressure"),
    ("a2", "contact half-width on the plate normal to x2"),
    ("a1_nodes", "a1 from the gaps of the deformed boundary nodes (edge by sqrt-gap extrapolation)"),
    ("a2_nodes", "a2 from the boundary nodes"),
    ("F1", "plate force normal to x1 per unit thickness (integral of contact pressure)"),
    ("F2", "plate force normal to x2"),
    ("p1", "mean contact pressure F1 / a1"),
    ("p2", "mean contact pressure F2 / a2"),
    ("Sigma1", "macroscopic stress -(a1 / b2) p1, Eq. 5"),
    ("Sigma2", "macroscopic stress -(a2 / b1) p2, Eq. 6"),
    ("Sigma_m", "mean macroscopic stress (Sigma1 + Sigma2) / 2"),
    ("max_penetration", "largest overlap of a surface node with a plate"),
    ("newton_iterations", "SNES iterations of the increment"),
    ("cutbacks", "failed attempts before the increment converged"),
    ("wall_time", "seconds spent on the increment"),
)
COLUMN_NAMES = tuple(c for c, _ in COLUMNS)


def result_paths(directory: Path, stem: str = "history") -> tuple[Path, Path, Path]:
    """(partial, final, failed) names of a result file: ``stem.partial.h5`` while it is
    written, renamed to ``stem.h5`` when complete or ``stem.failed.h5`` when not."""
    directory = Path(directory)
    return (directory / f"{stem}.partial.h5", directory / f"{stem}.h5", directory / f"{stem}.failed.h5")


class HistoryWriter:
    """Collects rows on every rank; rank 0 writes."""

    def __init__(self, directory: Path, comm, attrs: dict):
        self.directory = Path(directory)
        self.comm = comm
        self.rows: list[dict] = []
        self.partial, self.final, self.failed = result_paths(self.directory)
        if comm.rank == 0:
            import h5py

            self.directory.mkdir(parents=True, exist_ok=True)
            for stale in (self.final, self.failed, self.directory / "history.csv"):
                stale.unlink(missing_ok=True)
            self._h5 = h5py.File(self.partial, "w")
            for key, value in attrs.items():
                self._h5.attrs[key] = value if isinstance(value, (str, int, float)) else json.dumps(value)
            for name, doc in COLUMNS:
                ds = self._h5.create_dataset(name, shape=(0,), maxshape=(None,), dtype="f8", chunks=(256,))
                ds.attrs["description"] = doc
            self._h5.attrs["complete"] = False

    def append(self, row: dict) -> None:
        self.rows.append(row)
        if self.comm.rank == 0:
            n = len(self.rows)
            for name in COLUMN_NAMES:
                ds = self._h5[name]
                ds.resize((n,))
                ds[n - 1] = float(row[name])
            self._h5.flush()

    def finish(self, failure: str | None = None) -> Path:
        """Close; rename to history.h5 (and write history.csv) or to history.failed.h5."""
        target = self.final if failure is None else self.failed
        if self.comm.rank == 0:
            self._h5.attrs["complete"] = failure is None
            if failure is not None:
                self._h5.attrs["failure"] = failure
            self._h5.close()
            if failure is None:
                write_csv(self.directory / "history.csv", self.as_arrays())
            os.replace(self.partial, target)
        self.comm.barrier()
        return target

    def as_arrays(self) -> dict[str, np.ndarray]:
        return {name: np.array([r[name] for r in self.rows], dtype=float) for name in COLUMN_NAMES}


def write_csv(path: Path, columns: dict[str, np.ndarray]) -> None:
    tmp = Path(str(path) + ".partial")
    names = list(columns)
    data = np.column_stack([columns[n] for n in names]) if names else np.empty((0, 0))
    np.savetxt(tmp, data, delimiter=",", header=",".join(names), comments="", fmt="%.10g")
    os.replace(tmp, path)


def read_history(path: str | Path) -> dict[str, np.ndarray]:
    """All columns of a history file as numpy arrays, plus its attributes under 'attrs'."""
    import h5py

    with h5py.File(path, "r") as h5:
        out = {name: h5[name][...] for name in h5.keys()}
        out["attrs"] = dict(h5.attrs)
    return out
