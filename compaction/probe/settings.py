"""How a yield surface is probed: the settings and their allowed ranges (no FE imports).

See ``compaction.probe.procedure`` for what each setting does and why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from compaction.scene import Scene, SceneError, with_changes

#: retracting so its contact opens), strain probes along the flats next to the axes, the
#: compressive quadrant 0..90 with more of them near the hydrostatic direction, and the
#: mirror image psi <-> 90 - psi of every one of them.
DEFAULT_ANGLES = (-60.0, -20.0, -15.0, -10.0, 0.0, 15.0, 30.0, 40.0, 45.0, 50.0, 60.0, 75.0,
                  90.0, 100.0, 105.0, 110.0, 150.0)
#: Allowed probe angles: at psi = -90 (or 180) one plate only retracts and the other
#: stands still, so nothing is ever loaded; beyond -80 and 170 a probe needs a very long
#: path to yield.
ANGLE_RANGE = (-80.0, 170.0)


@dataclass(frozen=True)
class ProbeSettings:
    """How the surface is probed (``compaction.probe.procedure`` gives the why of each)."""

    angles: tuple = DEFAULT_ANGLES  # degrees, dE1 = dE2 tan(psi) from the unloaded state
    tangent_fraction: float = 0.02  # limit yield: tangent < this x the probe's elastic tangent
    unload_fraction: float = 0.02  # unload to Sigma_i = this x the loaded Sigma_i
    unload_tolerance: float = 0.005  # ... within this x max |Sigma_loaded|
    unload_max_trials: int = 25
    initial_increment: float = 4e-5  # probe strain t per increment (log strain); the elastic rise needs no smaller
    max_increment: float = 4e-5  # the points within 1.5e-3 sigma_Y of those in steps of 5e-6 (criterion.limit_yield)
    extra_strain: float = 0.0  # go on this far past the point of tangent_fraction / 2 (the points need none)
    max_strain: float = 0.02  # a probe that has not yielded by t = this failed
    mirror: bool = True  # on a precompact symmetric about y = x, take psi > 45 as the image of 90 - psi

    def __post_init__(self):
        object.__setattr__(self, "angles", tuple(float(a) for a in self.angles))


def validate_settings(s: ProbeSettings) -> ProbeSettings:
    """Check every field; raise ``SceneError`` naming the field and its allowed range."""

    def check(cond, name, value, allowed):
        if not cond:
            raise SceneError(f"probe.{name} = {value!r} is outside the allowed range: {allowed}")

    lo, hi = ANGLE_RANGE
    check(len(s.angles) >= 1, "angles", s.angles, "at least one angle")
    for a in s.angles:
        check(math.isfinite(a) and lo <= a <= hi, "angles", a, f"[{lo:g}, {hi:g}] degrees")
    check(len(set(round(a, 9) for a in s.angles)) == len(s.angles), "angles", s.angles, "no angle twice")
    check(0 < s.tangent_fraction <= 0.2, "tangent_fraction", s.tangent_fraction, "(0, 0.2]")
    check(0 < s.unload_fraction <= 0.2, "unload_fraction", s.unload_fraction, "(0, 0.2]")
    check(0 < s.unload_tolerance < s.unload_fraction, "unload_tolerance", s.unload_tolerance,
          f"(0, unload_fraction = {s.unload_fraction})")
    check(s.unload_max_trials >= 3, "unload_max_trials", s.unload_max_trials, ">= 3")
    check(0 < s.initial_increment <= s.max_increment <= 1e-3, "initial_increment",
          (s.initial_increment, s.max_increment), "0 < initial_increment <= max_increment <= 1e-3")
    check(s.extra_strain >= 0, "extra_strain", s.extra_strain, ">= 0")
    check(s.max_increment < s.max_strain <= 0.2, "max_strain", s.max_strain, "(max_increment, 0.2]")
    check(isinstance(s.mirror, bool), "mirror", s.mirror, "true or false")
    return s


def mirror_sources(angles) -> dict[float, float]:
    """{image: source} for the probes a precompact symmetric about y = x gives for free.

    On such a precompact (the hydrostatic path, probed on the mirrored quarter cell) the
    strain path dE1 = dE2 tan(psi) seen in the mirror y <-> x is dE2 = dE1 tan(psi), i.e.
    the path of 90 - psi: E_i - E_iu = -t (sin psi, cos psi) becomes -t (cos psi, sin psi)
    = -t (sin(90 - psi), cos(90 - psi)). So the probe at 90 - psi is the probe at psi with
    the indices 1 and 2 swapped, increment by increment (``procedure.mirrored_probe``).
    Each pair with both angles asked for is run once, from its angle below 45 deg (45 is
    its own image)."""
    asked = {round(a, 9): a for a in angles}
    return {asked[round(90.0 - a, 9)]: a for a in angles if a < 45.0 and round(90.0 - a, 9) in asked}


def probe_scene(scene: Scene) -> Scene:
    """The scene on the quarter cell (the probes are not symmetric about y = x). Only the
    square array: the other arrays' cells have no quarter cell (``SceneError``)."""
    if scene.array.kind != "square":
        raise SceneError(f"array.kind = {scene.array.kind!r} is outside the allowed range: 'square' for the "
                         "yield-surface probe (the other arrays' cells hold one path's symmetry only)")
    return with_changes(scene, mesh={"cell": "quarter"})


def settings_with(settings: ProbeSettings = ProbeSettings(), **changes) -> ProbeSettings:
    return validate_settings(replace(settings, **changes))
