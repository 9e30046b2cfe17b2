"""Unit-cell meshes from the gmsh script ``meshes/unit_cell.geo``, and the rank-independent
order of mesh nodes.

The script is the single description of the geometry (readable in the gmsh GUI too); this
module sets its parameters, meshes it on rank 0 and distributes it with dolfinx.

Under MPI each rank owns a part of the nodes, in an order that depends on the partition.
Everything written or measured on nodes is put in the order of the nodes' input (gmsh)
indices first (``NodeOrder``), so results do not depend on the number of ranks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from compaction.compat import MPI, dolfinx, model_to_mesh
from compaction.gmsh_script import generate, script_path, unit_cell_parameters
from compaction.gmsh_script import session as gmsh_session

# Physical curve tags of unit_cell.geo
SYMMETRY_X = 1  # x = 0, u_x = 0
SYMMETRY_Y = 2  # y = 0, u_y = 0
SURFACE = 3  # free surface, where the plates make contact
SYMMETRY_DIAGONAL = 4  # y = x in the eighth cell, u . (1, -1)/sqrt(2) = 0


@dataclass(frozen=True)
class UnitCellMesh:
    mesh: "dolfinx.mesh.Mesh"
    facet_tags: "dolfinx.mesh.MeshTags"
    eighth: bool
    radius: float


def unit_cell(
    radius: float = 1.0,
    size: float = 0.05,
    contact_ratio: float = 0.25,
    eighth: bool = False,
    order: int = 2,
    comm=MPI.COMM_WORLD,
) -> UnitCellMesh:
    """Mesh the quarter (or eighth) fibre of radius ``radius`` with gmsh.

    ``size`` is the element size on the free surface in units of the radius, and
    ``contact_ratio * size`` the size at the initial contact points. ``order`` is the
    geometric order (2 gives curved P2 triangles, whose nodes coincide with P2 dofs, so
    the updated-Lagrangian mesh motion carries the full P2 displacement).
    """
    mesh, facet_tags = mesh_from_script("unit_cell.geo", unit_cell_parameters(radius, size, contact_ratio, eighth),
                                        2, order, comm)
    return UnitCellMesh(mesh, facet_tags, eighth, radius)


def mirrored_quarter_cell(
    radius: float = 1.0,
    size: float = 0.05,
    contact_ratio: float = 0.25,
    order: int = 2,
    comm=MPI.COMM_WORLD,
) -> UnitCellMesh:
    """The quarter cell made of the eighth cell's mesh and its mirror image in y = x.

    Cells 0..m-1 (original cell index, the input order) are the eighth cell's m cells as
    ``unit_cell(..., eighth=True)`` makes them, node for node; cell m + i is the mirror
    image of cell i, with its nodes in the same local order (so the mirrored triangles
    are clockwise; the forms integrate with |det J|, and the facet normals stay outward).
    The nodes on the diagonal are shared. So the mesh is exactly symmetric about y = x,
    and a state computed on the eighth cell is a state of this quarter cell
    (``model.handoff.mirrored_across_diagonal``): a hydrostatic precompaction can run on
    the eighth cell, as any hydrostatic run does, and then be probed off the diagonal.
    Facet tags as in unit_cell.geo's quarter cell (no symmetry_diagonal).
    """
    params = unit_cell_parameters(radius, size, contact_ratio, True)
    with gmsh_session() as gmsh:
        if comm.rank == 0:
            generate(gmsh, "unit_cell.geo", params, 2, order)
            _mirror_model(gmsh)
        mesh, _, facet_tags = model_to_mesh(gmsh.model, comm, 0, gdim=2)
    mesh.topology.create_connectivity(mesh.topology.dim - 1, mesh.topology.dim)
    return UnitCellMesh(mesh, facet_tags, False, radius)


def _mirror_model(gmsh) -> None:
    """Replace gmsh's current model (the meshed eighth cell) by the mirrored quarter cell,
    as discrete entities: surfaces 1 (the eighth) and 2 (its image); curves 2 (y = 0),
    1 (x = 0, the image of y = 0), 3 and 5 (the two halves of the arc)."""
    m = gmsh.model
    tags, xyz, _ = m.mesh.getNodes()
    xyz = np.asarray(xyz).reshape(-1, 3)
    top = int(tags.max())

    def elements(dim, physical):
        out = []
        for entity in m.getEntitiesForPhysicalGroup(dim, physical):
            types, etags, enodes = m.mesh.getElements(dim, entity)
            out += [(t, np.asarray(e), np.asarray(n)) for t, e, n in zip(types, etags, enodes)]
        return out

    cells = elements(2, 1)
    y0, arc, diagonal = elements(1, SYMMETRY_Y), elements(1, SURFACE), elements(1, SYMMETRY_DIAGONAL)
    on_diagonal = np.unique(np.concatenate([n for _, _, n in diagonal]))
    keep = np.isin(tags, on_diagonal, invert=True)  # the nodes that get an image
    image = np.zeros(top + 1, dtype=np.uint64)  # node tag -> its image's tag (dolfinx wants 1..n)
    image[tags] = tags
    image[tags[keep]] = top + 1 + np.arange(keep.sum(), dtype=np.uint64)

    def mirror(enodes):
        return image[np.asarray(enodes, dtype=np.int64)]

    e_top = max(int(e.max()) for _, e, _ in cells + y0 + arc)  # the images' element tags follow

    def add(dim, entity, blocks, mirrored):
        if dim == 1:
            m.addDiscreteEntity(1, entity)
        for etype, etags, enodes in blocks:
            if mirrored:
                etags, enodes = etags + e_top, mirror(enodes)
            m.mesh.addElementsByType(entity, etype, etags, enodes)

    m.add("mirrored_quarter_cell")
    m.addDiscreteEntity(2, 1)
    m.addDiscreteEntity(2, 2)
    m.mesh.addNodes(2, 1, tags, xyz.reshape(-1))
    m.mesh.addNodes(2, 2, image[tags[keep]], xyz[keep][:, [1, 0, 2]].reshape(-1))
    add(2, 1, cells, False)
    add(2, 2, cells, True)
    add(1, 2, y0, False)
    add(1, 1, y0, True)
    add(1, 3, arc, False)
    add(1, 5, arc, True)
    m.addPhysicalGroup(2, [1, 2], 1, "fibre")
    m.addPhysicalGroup(1, [1], SYMMETRY_X, "symmetry_x")
    m.addPhysicalGroup(1, [2], SYMMETRY_Y, "symmetry_y")
    m.addPhysicalGroup(1, [3, 5], SURFACE, "surface")


def mesh_from_script(script: str, parameters: dict, dim: int, order: int = 2, comm=MPI.COMM_WORLD):
    """(mesh, facet_tags) of the gmsh script ``meshes/<script>`` with ``parameters`` set,
    meshed on rank 0 in ``dim`` dimensions at geometric ``order`` (2: curved P2 cells whose
    nodes are the P2 dofs, so the updated-Lagrangian motion carries the whole displacement)
    and distributed by dolfinx (input node order kept: ``NodeOrder``)."""
    script_path(script)
    with gmsh_session() as gmsh:
        if comm.rank == 0:
            generate(gmsh, script, parameters, dim, order)
        mesh, _, facet_tags = model_to_mesh(gmsh.model, comm, 0, gdim=dim)
    mesh.topology.create_connectivity(mesh.topology.dim - 1, mesh.topology.dim)
    return mesh, facet_tags


class NodeOrder:
    """Gathers values given on some owned nodes of every rank into the order of the nodes'
    input (gmsh) indices, on every rank (``root=None``) or on ``root`` only.

    ``nodes``: local geometry node indices, all owned by this rank (no ghosts, so every
    node is gathered once).
    """

    def __init__(self, mesh, nodes: np.ndarray, root: int | None = None):
        self.comm, self.root = mesh.comm, root
        nodes = np.asarray(nodes)
        if np.any(nodes >= mesh.geometry.index_map().size_local):
            raise ValueError("NodeOrder takes owned nodes only")
        ids = np.asarray(mesh.geometry.input_global_indices, dtype=np.int64)[nodes]
        gathered = self._collect(ids)
        self.ids = self.order = None
        if gathered is not None:
            self.order = np.argsort(gathered, kind="stable")
            self.ids = gathered[self.order]
            if self.ids.size > 1 and np.any(np.diff(self.ids) <= 0):
                raise ValueError("geometry input_global_indices are not unique")

    def _collect(self, local: np.ndarray):
        local = np.ascontiguousarray(local)
        if self.root is None:
            return np.concatenate(self.comm.allgather(local))
        parts = self.comm.gather(local, root=self.root)
        return np.concatenate(parts) if self.comm.rank == self.root else None

    def gather(self, local_values: np.ndarray):
        """The values of this rank's nodes (in the order given), gathered and put in input
        order; None on the ranks that do not receive them."""
        values = self._collect(local_values)
        return None if values is None else values[self.order]


def owned_nodes(mesh, nodes: np.ndarray) -> np.ndarray:
    """The entries of ``nodes`` (local geometry indices) that this rank owns."""
    nodes = np.asarray(nodes)
    return nodes[nodes < mesh.geometry.index_map().size_local]
