"""Finite-element yield surfaces of precompacts by probing (Secs. 4.3, 4.5, 6).

- ``settings``: what is probed and how (``ProbeSettings``, checked before any work);
- ``procedure``: precompact, unload, reload along strain paths (the FE part);
- ``criterion``: limit yield from a probe's stress history;
- ``store``: the ``yield_surface.h5`` file and its reader;
- ``surface``: the surface's geometry (polyline, convexity, vertex), numpy only.

Importing this package does not import dolfinx: ``probe_yield_surface`` loads the FE
procedure when it is called.
"""

from compaction.probe.criterion import YieldPoint, limit_yield, tangents
from compaction.probe.settings import (
    ANGLE_RANGE,
    DEFAULT_ANGLES,
    ProbeSettings,
    probe_scene,
    settings_with,
    validate_settings,
)
from compaction.probe.store import STEM, points_table, read_yield_surface
from compaction.probe.surface import (
    Vertex,
    convexity_defect,
    distance_to_polyline,
    radius_ratio,
    surface_polyline,
    surface_sensitivity,
    vertex_at,
)


def probe_yield_surface(scene, out, settings=ProbeSettings(), comm=None, log=None, ranks_per_probe=None):
    """Precompact, unload and reload along every angle; see ``procedure.probe_yield_surface``."""
    from compaction.probe import procedure

    if comm is None:
        from compaction.compat import MPI

        comm = MPI.COMM_WORLD
    return procedure.probe_yield_surface(scene, out, settings, comm=comm, log=log, ranks_per_probe=ranks_per_probe)


__all__ = [
    "ANGLE_RANGE", "DEFAULT_ANGLES", "STEM", "ProbeSettings", "Vertex", "YieldPoint", "convexity_defect",
    "distance_to_polyline", "limit_yield", "points_table", "probe_scene", "probe_yield_surface",
    "radius_ratio", "read_yield_surface", "settings_with", "surface_polyline", "surface_sensitivity", "tangents",
    "validate_settings", "vertex_at",
]
