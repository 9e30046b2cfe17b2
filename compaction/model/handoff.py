"""A problem's state handed from one communicator to another (a checkpoint that travels).

``IncrementalProblem.checkpoint`` copies each rank's local arrays; it can only be
restored into the same problem on the same partition. The yield-surface probe wants
more: compact once on many ranks, then give the unloaded state to several smaller groups
of ranks, each with its own copy of the cell (``probe.procedure``). The partitions differ,
so the state has to be written in terms that every partition of the same mesh shares:
the cells' *original* indices (their place in the mesher's list, ``original_cell_index``)
and, inside a cell, the element's own dof order, which depends only on the cell's vertex
order as the mesher gave it and not on the partition.

So every array of the checkpoint (the node coordinates and every function: displacement,
increment, stress, plastic strain, flow stress, the frozen return-map fields, the
Dirichlet data) is stored cell by cell, ``values[original cell, dof of the cell]``.
Shared dofs (a continuous field's nodes) are stored once per cell that has them; written
back, the cell of lowest original index wins (``localise``), so the array does not depend
on the partition's cell order. The state of a
quarter cell on the default mesh is a few MB, so it is gathered on one rank and broadcast:
no file, nothing to clean up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from compaction.compat import MPI, geometry_dofmap
from compaction.model.increment import Checkpoint


@dataclass(frozen=True)
class CellwiseState:
    """A ``Checkpoint`` laid out by original cell index (the same on every partition)."""

    geometry: np.ndarray  # (cells, nodes per cell, 3)
    arrays: dict  # name -> (cells, dofs per cell x block size)
    plate_positions: tuple


def _cell_dofs(V) -> np.ndarray:
    """Blocked local dof indices of every local cell (owned and ghost), (cells, dofs x bs)."""
    dofs = np.asarray(V.dofmap.list)
    bs = V.dofmap.bs
    return (dofs[:, :, None] * bs + np.arange(bs)).reshape(dofs.shape[0], -1)


def _original_cells(mesh) -> np.ndarray:
    return np.asarray(mesh.topology.original_cell_index, dtype=np.int64)


def gather_state(problem, checkpoint: Checkpoint, comm, root: int = 0) -> CellwiseState | None:
    """``checkpoint`` (taken from ``problem``) by original cell index, on rank ``root`` of
    ``comm`` (the problem's communicator); None on the other ranks. Collective."""
    mesh = problem.mesh
    owned = mesh.topology.index_map(mesh.topology.dim).size_local
    cells = _original_cells(mesh)[:owned]
    parts = {"geometry": checkpoint.geometry[np.asarray(geometry_dofmap(mesh))[:owned]]}
    for name, f in problem.state_functions().items():
        parts[name] = checkpoint.arrays[name][_cell_dofs(f.function_space)[:owned]]
    gathered = comm.gather((cells, parts), root=root)
    if comm.rank != root:
        return None
    n = sum(len(c) for c, _ in gathered)
    out = {}
    for name, block in gathered[0][1].items():
        whole = np.empty((n,) + block.shape[1:], dtype=block.dtype)
        seen = np.zeros(n, dtype=bool)
        for c, p in gathered:
            whole[c] = p[name]
            seen[c] = True
        if not seen.all():
            raise ValueError("original_cell_index does not number the cells 0..n-1 once each")
        out[name] = whole
    geometry = out.pop("geometry")
    return CellwiseState(geometry, out, checkpoint.plate_positions)


def _first_cell_wins(targets: np.ndarray, cells: np.ndarray):
    """Flat positions of ``targets`` (cells x entries, local indices) and, for each, the
    (cell, entry) that writes it: the cell of lowest original index among those sharing
    it, so the result does not depend on the partition's cell order."""
    order = np.argsort(cells, kind="stable")
    flat = targets[order].reshape(-1)
    positions, first = np.unique(flat, return_index=True)
    return positions, order[first // targets.shape[1]], first % targets.shape[1]


def localise(problem, state: CellwiseState) -> Checkpoint:
    """The ``Checkpoint`` of ``problem`` (any partition of the same mesh) holding ``state``.

    Every local cell, ghosts included, writes its values: that covers every local dof and
    node. Where cells sharing a dof carry different values (only a mirrored state can:
    ``mirrored_across_diagonal``, by the symmetry-line penalty's tiny violation), the
    cell of lowest original index wins, on every partition alike."""
    mesh = problem.mesh
    cells = _original_cells(mesh)
    x = mesh.geometry.x.copy()
    dm = np.asarray(geometry_dofmap(mesh))
    if state.geometry.shape[1:] != (dm.shape[1], x.shape[1]) or cells.max(initial=-1) >= len(state.geometry):
        raise ValueError("the handed-over state belongs to another mesh")
    cells = cells[: len(dm)]
    at, c, k = _first_cell_wins(dm, cells)
    x[at] = state.geometry[cells[c], k]
    arrays = {}
    for name, f in problem.state_functions().items():
        idx = _cell_dofs(f.function_space)
        if name not in state.arrays or state.arrays[name].shape[1] != idx.shape[1]:
            raise ValueError(f"the handed-over state has no matching array {name!r}")
        a = np.empty_like(f.x.array)
        at, c, k = _first_cell_wins(idx, cells[: len(idx)])
        a[at] = state.arrays[name][cells[c], k]
        arrays[name] = a
    return Checkpoint(geometry=x, arrays=arrays, plate_positions=state.plate_positions)


def mirrored_across_diagonal(state: CellwiseState, target) -> CellwiseState:
    """The quarter-cell state of an eighth-cell ``state``, for the problem ``target`` on
    ``mesh.mirrored_quarter_cell`` (the same elements as the eighth cell's problem). Its
    cells 0..m-1 are the eighth's, cell m + i the mirror image of cell i in y = x with the
    same local node order, so cell m + i carries cell i's values reflected, R = [[0, 1], [1, 0]]:
    vectors (u, du) swap their components, the stress (xx, yy, zz, xy) swaps xx and yy,
    scalars (plastic strain, flow stress, the frozen return) are copied. The plates move
    together on the hydrostatic path: (b,) -> (b, b). The Dirichlet data of a committed
    state are the rollers' zero increments, in both cells."""
    swaps = {1: None, 2: [1, 0], 4: [1, 0, 2, 3]}  # block size -> the reflection's component order
    arrays = {}
    for name, f in target.state_functions().items():
        if name.startswith("dirichlet"):
            if any(np.any(v != 0.0) for k, v in state.arrays.items() if k.startswith("dirichlet")):
                raise ValueError("only zero Dirichlet data (rollers) can be mirrored")
            arrays[name] = np.zeros((2 * len(state.geometry), _cell_dofs(f.function_space).shape[1]))
            continue
        bs = f.function_space.dofmap.bs
        v = state.arrays.get(name)
        if bs not in swaps or v is None or v.shape[1] != _cell_dofs(f.function_space).shape[1]:
            raise ValueError(f"{name!r}: not in the eighth cell's state, or no reflection for a block of {bs}")
        w = v if swaps[bs] is None else v.reshape(len(v), -1, bs)[:, :, swaps[bs]].reshape(v.shape)
        arrays[name] = np.concatenate([v, w])
    geometry = np.concatenate([state.geometry, state.geometry[:, :, [1, 0, 2]]])
    (b,) = state.plate_positions
    return CellwiseState(geometry, arrays, (b, b))


def hand_over(problem, checkpoint: Checkpoint, source_comm, world=MPI.COMM_WORLD) -> CellwiseState:
    """Gather ``checkpoint`` of ``problem`` (living on ``source_comm``, whose rank 0 is rank
    0 of ``world``; ``problem`` is None on ranks of ``world`` outside it) and broadcast it
    to every rank of ``world``. Collective on ``world``."""
    state = gather_state(problem, checkpoint, source_comm) if problem is not None else None
    return world.bcast(state, root=0)
