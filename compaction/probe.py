"""Finite-element yield surface of a precompact by probing (Secs. 4.3, 4.5 and 6).

The paper's procedure (Sec. 4.3): "The unit cell ... was first compacted to the required
relative density, and then unloaded elastically to almost zero macroscopic stress. The
limit yield surface of the compact at this relative density was determined by reloading
the compact along various stress and strain paths until it yields; the values of the
macroscopic stresses Sigma1 and Sigma2 at limit yield are used. The reloading paths
comprise the proportional stress path of unconstrained uniaxial compression, and a number
of proportional strain paths dE1 = dE2 tan(psi)." Sec. 6 applies it to closed-die
precompacts, Sec. 4.5 (Fig. 13) to Stage II.

Here, step by step (``probe_yield_surface`` does them all):

1. ``precompact``: the quarter cell (never the eighth: the probes break the y = x
   symmetry) is compacted along the scene's path to its target (Secs. 2.1, 5).
2. ``unload``: the plates are moved back until both macroscopic stresses are a small
   fraction ``unload_fraction`` (default 2 %) of their loaded values. The forces are a
   nonlinear function of the two plate positions (the flattened contacts spring back and
   shrink, and they carry no tension, so below zero force the map is flat), so the
   unloaded positions are found by a secant (Broyden) iteration on the two stresses,
   each trial being a fresh unloading from the loaded state straight to the trial plate
   positions (a restore of the loaded checkpoint, so over-shooting trials leave no
   trace). The residual fraction is "almost zero" as in the paper and keeps both
   contacts closed, where the iteration has a slope to work with. Reversing the loading
   path instead would not do: after closed-die loading (E1 fixed) reversing it leaves a
   lateral stress Sigma1 locked in.
3. The unloaded state is checkpointed (``IncrementalProblem.checkpoint``) and every probe
   starts from it by ``restore``; the precompaction runs once.
4. ``reload``: from the unloaded plate positions b_u the plates follow the proportional
   strain path dE1 = dE2 tan(psi), E_i - E_iu = -t (sin psi, cos psi), t >= 0. For
   0 <= psi <= 90 both plates advance (or one stands still); for psi < 0 plate 1
   retracts (psi > 90: plate 2), and once it retracts faster than the material spreads
   sideways its contact opens and the probe is the paper's unconstrained uniaxial
   compression, Sigma1 = 0 exactly (the contacts carry no tension). The defaults
   psi = -60 and 150 deg do that from the first increment (|tan psi| > 1 > a_i / b_j,
   the sideways spread rate of the opposing-contact mechanism D).
5. ``limit_yield``: the limit yield point of a probe is the macroscopic stress at the
   first increment where the tangent stiffness |dSigma / dt| (the stress rate per unit
   probe strain) has fallen below ``tangent_fraction`` (default 0.02) times its largest
   value on that probe (the elastic stiffness, reached once the contacts have closed
   again). Why this and not a plastic-strain offset: the elastic reloading is not
   linear (the sprung-back contacts re-flatten, so the stiffness rises from about half
   to its full value on the way up), so an offset from an elastic line counts that
   re-flattening as plastic strain; the tangent only ever rises during elastic reloading
   and drops by two to three orders of magnitude at limit yield (measured at D = 0.80:
   about 4000 sigma_Y elastic, 1 to 40 sigma_Y after yield, the latter from geometric
   hardening as the probe keeps densifying), so any fraction between about 0.01 and 0.05
   picks the same knee. Each probe runs past the point for half the fraction (plus
   ``extra_strain``), so the points for half and twice the fraction come from the same
   run and their spread is recorded as the sensitivity of the surface to this choice.

Output (``probe_yield_surface``): ``yield_surface.h5`` (written as
``yield_surface.partial.h5`` and renamed when done, or kept as
``yield_surface.failed.h5`` with the reason when the precompaction or the unloading
fails; the naming of ``compaction.observers.history``) and ``yield_points.csv``. A probe
whose solve fails is recorded as failed with its reason and the others go on.
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from compaction.compat import MPI, software_versions
from compaction.scene import Scene, SceneError, scene_to_toml, validate, with_changes

#: Probe angles (degrees): the uniaxial stress points on both axes (plate 1, resp. 2,
#: retracting so its contact opens), strain probes along the flats next to the axes, the
#: compressive quadrant 0..90 with more of them near the hydrostatic direction, and the
#: mirror image psi <-> 90 - psi of every one of them.
DEFAULT_ANGLES = (-60.0, -20.0, -15.0, -10.0, 0.0, 15.0, 30.0, 40.0, 45.0, 50.0, 60.0, 75.0,
                  90.0, 100.0, 105.0, 110.0, 150.0)
#: Allowed probe angles: at psi = -90 (or 180) one plate only retracts and the other
#: stands still, so nothing is ever loaded; beyond -80 and 170 a probe needs a very long
#: path to yield.
ANGLE_RANGE = (-80.0, 170.0)
STEM = "yield_surface"


class ProbeFailure(RuntimeError):
    """The precompaction, the unloading or a probe did not get where it was going."""


@dataclass(frozen=True)
class ProbeSettings:
    """How the surface is probed (see the module docstring for the why of each)."""

    angles: tuple = DEFAULT_ANGLES  # degrees, dE1 = dE2 tan(psi) from the unloaded state
    tangent_fraction: float = 0.02  # limit yield: tangent < this x the probe's elastic tangent
    unload_fraction: float = 0.02  # unload to Sigma_i = this x the loaded Sigma_i
    unload_tolerance: float = 0.005  # ... within this x max |Sigma_loaded|
    unload_max_trials: int = 25
    initial_increment: float = 5e-6  # probe strain t per increment (log strain)
    max_increment: float = 2e-5  # resolution of the yield point: k_y * 2e-5 ~ 1e-3 sigma_Y
    extra_strain: float = 1e-4  # keep going this far past the point of tangent_fraction / 2
    max_strain: float = 0.02  # a probe that has not yielded by t = this failed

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
    return s


def probe_scene(scene: Scene) -> Scene:
    """The scene on the quarter cell (the probes are not symmetric about y = x)."""
    return with_changes(scene, mesh={"cell": "quarter"})


# --------------------------------------------------------------------------- measuring


def macroscopic_stress(problem) -> np.ndarray:
    """(Sigma1, Sigma2) = (-F1 / b2, -F2 / b1), Eqs. 5-6, at the current plate positions."""
    F = problem.plate_forces()
    b = plate_positions(problem)
    return np.array([-F[0] / b[1], -F[1] / b[0]])


def plate_positions(problem) -> np.ndarray:
    return np.array([float(b.value) for b in problem.plate_positions])


def _row(problem, R0: float, t: float) -> dict:
    F = problem.plate_forces()
    a = problem.contact_lengths()
    b = plate_positions(problem)
    return dict(t=t, E1=math.log(b[0] / R0), E2=math.log(b[1] / R0), b1=b[0], b2=b[1],
                F1=F[0], F2=F[1], a1=a[0], a2=a[1], Sigma1=-F[0] / b[1], Sigma2=-F[1] / b[0])


def _march_to(cell, positions_of, target, control, on_increment=None):
    from compaction.solver.stepping import march

    problem = cell.problem
    return march(problem, cell.solver, lambda lam0, lam1: problem.set_plate_positions(positions_of(lam1)),
                 target, control, on_increment=on_increment)


# --------------------------------------------------------------------------- 1. precompact


@dataclass
class Precompact:
    cell: object  # compaction.simulation.UnitCell (quarter cell), at the loaded state
    rows: list  # the loading history, one row per increment (UnitCell.measure)
    wall_time: float

    @property
    def loaded(self) -> dict:
        return self.rows[-1]


def precompact(scene: Scene, comm=MPI.COMM_WORLD) -> Precompact:
    """Compact the quarter cell along the scene's path to its target (Secs. 2.1, 5)."""
    from compaction.simulation import UnitCell, step_control, target_lam
    from compaction.solver.stepping import SolveFailure, march

    t0 = time.perf_counter()
    scene = probe_scene(scene)
    cell = UnitCell(scene, comm)
    rows = []
    try:
        march(cell.problem, cell.solver, cell.apply_load, target_lam(scene), step_control(scene),
              on_increment=lambda inc: rows.append(cell.measure(inc.lam)),
              describe=lambda lam: f"D = {cell.path.density(lam):.5f}")
    except SolveFailure as err:
        cell.solver.destroy()
        raise ProbeFailure(f"precompaction failed: {err}") from err
    return Precompact(cell, rows, time.perf_counter() - t0)


# --------------------------------------------------------------------------- 2. unload


@dataclass
class Unloaded:
    b_loaded: np.ndarray
    Sigma_loaded: np.ndarray
    b: np.ndarray  # unloaded plate positions
    Sigma: np.ndarray  # macroscopic stress there
    trials: int
    stiffness: np.ndarray  # secant dSigma/dE (2 x 2) of the last Broyden update
    wall_time: float


def unload(cell, settings: ProbeSettings = ProbeSettings()) -> Unloaded:
    """Move the plates back until Sigma = unload_fraction * Sigma_loaded (Sec. 4.3).

    Unknowns e = ln(b / b_loaded) >= 0 (the retraction strains). The starting Jacobian
    dSigma/de is measured by two elastic trials (one plate at a time, by a tenth of the
    matrix yield strain); then Broyden's secant updates. A trial that opens a contact
    (its force is exactly zero, where the map has no slope) is pulled back halfway to the
    last good point. Leaves the problem at the unloaded state.
    """
    from compaction.solver.stepping import SolveFailure, StepControl

    t0 = time.perf_counter()
    problem = cell.problem
    loaded = problem.checkpoint()
    bL = plate_positions(problem)
    SL = macroscopic_stress(problem)
    if np.any(SL >= 0):
        raise ProbeFailure(f"the loaded state has an open contact (Sigma = {SL}); nothing to unload")
    target = settings.unload_fraction * SL
    tol = settings.unload_tolerance * np.abs(SL).max()
    control = StepControl(initial=0.25, maximum=0.5, minimum=1e-4, grow=2.0, easy_iterations=8)

    def trial(e):
        problem.restore(loaded)
        try:
            _march_to(cell, lambda s: bL * np.exp(s * e), 1.0, control)
        except SolveFailure as err:
            raise ProbeFailure(f"unloading to retraction {e} failed: {err}") from err
        return macroscopic_stress(problem)

    delta = 0.1 * cell.scene.material.yield_strain
    J = np.column_stack([(trial(np.array([delta, 0.0])) - SL) / delta,
                         (trial(np.array([0.0, delta])) - SL) / delta])
    e, S, trials = np.zeros(2), SL.copy(), 2
    while True:
        if np.all(np.abs(S - target) <= tol):
            break
        if trials >= settings.unload_max_trials:
            raise ProbeFailure(f"unloading did not reach Sigma = {target} within {tol:.3g} in "
                               f"{trials} trials (last Sigma = {S}, retraction {e})")
        step = np.linalg.solve(J, target - S)
        while True:
            e_new = np.maximum(e + step, 0.0)
            S_new = trial(e_new)
            trials += 1
            if np.all(S_new < 0) or trials >= settings.unload_max_trials:
                break
            step *= 0.5  # a contact opened: no slope there, come back halfway
        de, dS = e_new - e, S_new - S
        if de @ de > 0:
            J = J + np.outer(dS - J @ de, de) / (de @ de)
        e, S = e_new, S_new
    return Unloaded(bL, SL, plate_positions(problem), S, trials, J, time.perf_counter() - t0)


# --------------------------------------------------------------------------- 4-5. reload


@dataclass
class YieldPoint:
    Sigma1: float
    Sigma2: float
    t: float  # probe strain at yield
    index: int  # row of the probe history


def tangents(t: np.ndarray, S1: np.ndarray, S2: np.ndarray) -> np.ndarray:
    """|dSigma/dt| over each increment (entry i: from row i - 1 to row i; entry 0 nan)."""
    k = np.full(len(t), np.nan)
    if len(t) > 1:
        k[1:] = np.hypot(np.diff(S1), np.diff(S2)) / np.diff(t)
    return k


def limit_yield(t, S1, S2, fraction: float) -> YieldPoint | None:
    """The limit yield point of one probe: the stress at the first increment whose
    tangent |dSigma/dt| is below ``fraction`` times the largest tangent before it (the
    elastic stiffness of the reloading). None if the probe has not got there."""
    t, S1, S2 = (np.asarray(x, dtype=float) for x in (t, S1, S2))
    k = tangents(t, S1, S2)
    k_max = 0.0
    for i in range(1, len(t)):
        if k_max > 0 and k[i] < fraction * k_max:
            return YieldPoint(float(S1[i]), float(S2[i]), float(t[i]), i)
        k_max = max(k_max, k[i])
    return None


@dataclass
class ProbeResult:
    psi: float
    status: str  # "done" or "failed"
    reason: str | None
    history: dict  # column -> array, row 0 the unloaded state
    yield_point: YieldPoint | None
    low: YieldPoint | None  # with tangent_fraction / 2
    high: YieldPoint | None  # with tangent_fraction * 2
    elastic_tangent: float
    increments: int
    newton_iterations: int
    wall_time: float

    @property
    def contact_open(self) -> tuple[bool, bool]:
        """Whether contact 1 / 2 carries no force at the yield point (a uniaxial point)."""
        if self.yield_point is None:
            return (False, False)
        i = self.yield_point.index
        return (bool(self.history["F1"][i] == 0.0), bool(self.history["F2"][i] == 0.0))

    @property
    def sensitivity(self) -> float:
        """|Sigma(fraction / 2) - Sigma(2 fraction)| / |Sigma(fraction)|; nan if unknown."""
        if self.yield_point is None or self.low is None or self.high is None:
            return float("nan")
        d = math.hypot(self.low.Sigma1 - self.high.Sigma1, self.low.Sigma2 - self.high.Sigma2)
        return d / math.hypot(self.yield_point.Sigma1, self.yield_point.Sigma2)


PROBE_COLUMNS = ("t", "E1", "E2", "b1", "b2", "F1", "F2", "a1", "a2", "Sigma1", "Sigma2",
                 "tangent", "newton_iterations", "cutbacks")


class _Done(Exception):
    pass


def reload(cell, start, b_unloaded, psi: float, settings: ProbeSettings = ProbeSettings()) -> ProbeResult:
    """Restore ``start`` and reload along dE1 = dE2 tan(psi) until limit yield (Sec. 4.3).

    The probe goes on past the point of tangent_fraction / 2 by ``extra_strain`` (so the
    points of half and twice the fraction are known) or fails at t = max_strain.
    """
    from compaction.solver.stepping import SolveFailure, StepControl

    t0 = time.perf_counter()
    problem = cell.problem
    problem.restore(start)
    b_u = np.asarray(b_unloaded, dtype=float)
    s = np.array([math.sin(math.radians(psi)), math.cos(math.radians(psi))])
    rows = [dict(_row(problem, cell.R0, 0.0), newton_iterations=0, cutbacks=0)]
    fraction = settings.tangent_fraction
    state = {"its": 0, "stop_at": None}

    def on_increment(inc):
        rows.append(dict(_row(problem, cell.R0, inc.lam), newton_iterations=inc.result.iterations,
                         cutbacks=inc.cutbacks))
        state["its"] += inc.result.iterations
        if state["stop_at"] is None:
            low = limit_yield([r["t"] for r in rows], [r["Sigma1"] for r in rows],
                              [r["Sigma2"] for r in rows], 0.5 * fraction)
            if low is not None:
                state["stop_at"] = low.t + settings.extra_strain
        if state["stop_at"] is not None and inc.lam >= state["stop_at"] - 1e-15:
            raise _Done

    control = StepControl(settings.initial_increment, settings.max_increment, 1e-10,
                          grow=1.5, cut=0.5, easy_iterations=6)
    status, reason = "done", None
    try:
        _march_to(cell, lambda lam: b_u * np.exp(-lam * s), settings.max_strain, control, on_increment)
    except _Done:
        pass
    except SolveFailure as err:
        status, reason = "failed", str(err)
    hist = {c: np.array([r[c] for r in rows], dtype=float) for c in PROBE_COLUMNS if c != "tangent"}
    hist["tangent"] = tangents(hist["t"], hist["Sigma1"], hist["Sigma2"])
    points = [limit_yield(hist["t"], hist["Sigma1"], hist["Sigma2"], f) for f in (fraction, 0.5 * fraction, 2 * fraction)]
    if status == "done" and state["stop_at"] is None:
        status, reason = "failed", f"no limit yield by t = {settings.max_strain}"
    if status == "failed" and points[0] is not None and reason and "Newton" in reason:
        reason += f" (after limit yield at t = {points[0].t:.3g})"
    k = hist["tangent"][1:]
    return ProbeResult(psi, status, reason, hist, *points,
                       elastic_tangent=float(np.nanmax(k)) if len(k) else float("nan"),
                       increments=len(rows) - 1, newton_iterations=state["its"],
                       wall_time=time.perf_counter() - t0)


# --------------------------------------------------------------------------- the whole job


@dataclass
class SurfaceResult:
    scene: Scene
    settings: ProbeSettings
    precompact: Precompact | None
    unloaded: Unloaded | None
    probes: list = field(default_factory=list)
    failure: str | None = None
    path: Path | None = None
    wall_time: float = 0.0

    @property
    def complete(self) -> bool:
        return self.failure is None and all(p.status == "done" for p in self.probes)

    def points(self) -> dict[str, np.ndarray]:
        """Yield points as columns (nan for failed probes), as in yield_points.csv."""
        return _points_table(self.probes)


def _nan_point(p):
    return (p.Sigma1, p.Sigma2) if p is not None else (math.nan, math.nan)


def _points_table(probes) -> dict[str, np.ndarray]:
    cols = {k: [] for k in ("psi", "done", "Sigma1", "Sigma2", "t_yield", "Sigma1_low", "Sigma2_low",
                            "Sigma1_high", "Sigma2_high", "sensitivity", "contact1_open",
                            "contact2_open", "elastic_tangent", "increments", "wall_time")}
    for p in probes:
        y = p.yield_point if p.status == "done" else None
        cols["psi"].append(p.psi)
        cols["done"].append(1.0 if p.status == "done" else 0.0)
        s1, s2 = _nan_point(y)
        cols["Sigma1"].append(s1)
        cols["Sigma2"].append(s2)
        cols["t_yield"].append(y.t if y else math.nan)
        lo, hi = _nan_point(p.low if y else None), _nan_point(p.high if y else None)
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
    return {k: np.array(v, dtype=float) for k, v in cols.items()}


def _group_name(psi: float) -> str:
    return f"psi={psi:+08.3f}"


class _Writer:
    """yield_surface.partial.h5 on rank 0, renamed at the end (observers.history naming)."""

    def __init__(self, out: Path, comm, attrs: dict):
        from compaction.observers.history import result_paths

        self.out, self.comm = Path(out), comm
        self.partial, self.final, self.failed = result_paths(self.out, STEM)
        self.csv = self.out / "yield_points.csv"
        if comm.rank == 0:
            import h5py

            self.out.mkdir(parents=True, exist_ok=True)
            for stale in (self.final, self.failed, self.csv):
                stale.unlink(missing_ok=True)
            self.h5 = h5py.File(self.partial, "w")
            for k, v in attrs.items():
                self.h5.attrs[k] = v if isinstance(v, (str, int, float)) else json.dumps(v)
            self.h5.attrs["complete"] = False

    def group(self, name: str, columns: dict, attrs: dict) -> None:
        if self.comm.rank != 0:
            return
        g = self.h5.require_group(name)
        for k, v in columns.items():
            if k in g:
                del g[k]
            g.create_dataset(k, data=np.asarray(v, dtype=float))
        for k, v in attrs.items():
            g.attrs[k] = "" if v is None else v
        self.h5.flush()

    def finish(self, result: SurfaceResult) -> Path:
        from compaction.observers.history import write_csv

        target = self.final if result.failure is None else self.failed
        if self.comm.rank == 0:
            table = result.points()
            self.group("yield_points", table, {"tangent_fraction": result.settings.tangent_fraction})
            self.h5.attrs["complete"] = result.complete
            self.h5.attrs["failure"] = result.failure or ""
            self.h5.attrs["failed_probes"] = json.dumps([p.psi for p in result.probes if p.status != "done"])
            self.h5.close()
            if result.failure is None:
                write_csv(self.csv, table)
            os.replace(self.partial, target)
        self.comm.barrier()
        return target


def probe_yield_surface(scene: Scene, out: str | Path, settings: ProbeSettings = ProbeSettings(),
                        comm=MPI.COMM_WORLD, log=None) -> SurfaceResult:
    """Precompact, unload, checkpoint, then reload along every angle (Secs. 4.3, 6).

    Writes ``out/yield_surface.h5`` and ``out/yield_points.csv`` (see the module
    docstring); returns the results. ``log(str)`` (rank 0) hears about each stage.
    """
    t_start = time.perf_counter()
    scene = probe_scene(validate(scene))
    settings = validate_settings(settings)
    say = (lambda msg: log(msg)) if (log is not None and comm.rank == 0) else (lambda msg: None)
    out = Path(out)
    if comm.rank == 0:
        out.mkdir(parents=True, exist_ok=True)
        (out / "scene.toml").write_text(scene_to_toml(scene))
    writer = _Writer(out, comm, {"scene": scene_to_toml(scene), "settings": asdict(settings),
                                 "software": software_versions(), "mpi_ranks": comm.size})
    result = SurfaceResult(scene, settings, None, None)
    pre = None
    try:
        pre = precompact(scene, comm)
        result.precompact = pre
        cols = {k: [r[k] for r in pre.rows] for k in pre.rows[0]} if pre.rows else {}
        writer.group("precompact", cols, {"wall_time": pre.wall_time, "psi": scene.psi})
        L = pre.loaded
        say(f"precompacted to D = {L['D']:.4f}: Sigma = ({L['Sigma1']:.4f}, {L['Sigma2']:.4f}) "
            f"in {pre.wall_time:.1f} s")
        un = unload(pre.cell, settings)
        result.unloaded = un
        writer.group("unload", {"b_loaded": un.b_loaded, "Sigma_loaded": un.Sigma_loaded, "b": un.b,
                                "Sigma": un.Sigma, "stiffness": un.stiffness.reshape(-1)},
                     {"trials": un.trials, "wall_time": un.wall_time})
        say(f"unloaded to Sigma = ({un.Sigma[0]:.4f}, {un.Sigma[1]:.4f}) in {un.trials} trials, "
            f"{un.wall_time:.1f} s")
        start = pre.cell.problem.checkpoint()
        for psi in settings.angles:
            try:
                p = reload(pre.cell, start, un.b, psi, settings)
            except Exception as err:  # anything else: record it, go on with the others
                p = ProbeResult(psi, "failed", f"{type(err).__name__}: {err}", {c: np.zeros(0) for c in PROBE_COLUMNS},
                                None, None, None, math.nan, 0, 0, 0.0)
            result.probes.append(p)
            y = p.yield_point
            writer.group(f"probes/{_group_name(psi)}", p.history, {
                "psi": psi, "status": p.status, "reason": p.reason or "",
                "yield_Sigma1": y.Sigma1 if y else math.nan, "yield_Sigma2": y.Sigma2 if y else math.nan,
                "yield_index": y.index if y else -1, "elastic_tangent": p.elastic_tangent,
                "sensitivity": p.sensitivity, "wall_time": p.wall_time})
            if p.status == "done":
                say(f"psi = {psi:7.2f}: yield at Sigma = ({y.Sigma1:.4f}, {y.Sigma2:.4f}), t = {y.t:.2e}, "
                    f"{p.increments} increments, {p.wall_time:.1f} s, sensitivity {p.sensitivity:.2%}")
            else:
                say(f"psi = {psi:7.2f}: FAILED: {p.reason}")
    except ProbeFailure as err:
        result.failure = str(err)
        say(f"FAILED: {err}")
    finally:
        if pre is not None:
            pre.cell.solver.destroy()  # collective, in the same order on every rank
    result.wall_time = time.perf_counter() - t_start
    if comm.rank == 0:
        writer.h5.attrs["wall_time"] = result.wall_time
    result.path = writer.finish(result)
    return result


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


# --------------------------------------------------------------------------- analysis


def surface_polyline(S1, S2) -> np.ndarray:
    """The finite yield points as an (n, 2) array ordered by their polar angle
    theta = atan2(-Sigma2, -Sigma1) in the compressive quadrant: the FE yield surface as
    a polyline from the Sigma1 axis (theta = 0) to the Sigma2 axis (theta = 90 deg)."""
    P = np.column_stack([np.asarray(S1, float), np.asarray(S2, float)])
    P = P[np.all(np.isfinite(P), axis=1)]
    theta = np.arctan2(-P[:, 1], -P[:, 0])
    return P[np.argsort(theta, kind="stable")]


def distance_to_polyline(point, poly: np.ndarray) -> float:
    """Euclidean distance from ``point`` to the polyline ``poly`` (n, 2)."""
    x = np.asarray(point, float)
    if len(poly) == 1:
        return float(np.hypot(*(x - poly[0])))
    a, b = poly[:-1], poly[1:]
    ab = b - a
    w = np.einsum("ij,ij->i", x - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
    q = a + np.clip(w, 0.0, 1.0)[:, None] * ab
    return float(np.min(np.hypot(*(x - q).T)))


def surface_sensitivity(table: dict, scale: float) -> float:
    """How far the yield points for half and for twice the tangent fraction lie from the
    surface of the nominal points (max over probes, divided by ``scale``, e.g. the loading
    stress |Sigma_L|). A point that slides along the surface as the fraction changes
    (a strain probe whose direction is not normal to the surface there) does not count:
    the surface, not each point, is what must not depend on the definition."""
    poly = surface_polyline(table["Sigma1"], table["Sigma2"])
    d = [distance_to_polyline((table[f"Sigma1_{w}"][i], table[f"Sigma2_{w}"][i]), poly)
         for w in ("low", "high") for i in range(len(table["psi"]))
         if np.isfinite(table[f"Sigma1_{w}"][i]) and np.isfinite(table["Sigma1"][i])]
    return max(d) / scale if d else float("nan")


def convexity_defect(S1, S2) -> float:
    """Largest distance by which a yield point lies inside the convex hull of all the
    points and the origin (0 for a convex surface; Drucker's postulate makes the limit
    surface of the stable elastic-plastic cell convex)."""
    from scipy.spatial import ConvexHull

    P = surface_polyline(S1, S2)
    pts = np.vstack([P, [[0.0, 0.0]]])
    hull = ConvexHull(pts)
    # facets: n . x + c <= 0 inside; distance inside = -(n . x + c)
    depth = -(pts[:-1] @ hull.equations[:, :2].T + hull.equations[:, 2])
    return float(max(0.0, depth.min(axis=1).max()))


@dataclass(frozen=True)
class Vertex:
    """Two measures of a vertex of the surface at the loading point Sigma_L (Secs. 4.3, 6).

    ``cone``: the probe angles psi (degrees, contiguous around the loading direction)
    whose limit yield points lie within ``tolerance`` x |Sigma_L| of Sigma_L, i.e. a lower
    bound on the normal cone there: on a smooth surface one strain direction alone is
    normal at a point, so the cone has zero width; at a vertex it has a finite one.
    ``angle``: the interior angle (degrees) at Sigma_L between the chords to the nearest
    yield points on either side (in polar angle) that are at least ``min_distance`` x
    |Sigma_L| from it: near 180 deg on a smooth surface, well below it at a corner."""

    cone: tuple[float, float] | None
    angle: float
    tolerance: float
    min_distance: float

    @property
    def cone_width(self) -> float:
        return self.cone[1] - self.cone[0] if self.cone else 0.0


def vertex_at(loading, psi, S1, S2, tolerance: float = 0.01, min_distance: float = 0.05) -> Vertex:
    SL = np.asarray(loading, float)
    scale = float(np.hypot(*SL))
    psi, S1, S2 = (np.asarray(x, float) for x in (psi, S1, S2))
    ok = np.isfinite(S1) & np.isfinite(S2)
    psi, S1, S2 = psi[ok], S1[ok], S2[ok]
    order = np.argsort(psi)
    psi, S1, S2 = psi[order], S1[order], S2[order]
    dist = np.hypot(S1 - SL[0], S2 - SL[1]) / scale
    cone = None
    if len(psi):
        i0 = int(np.argmin(dist))
        if dist[i0] <= tolerance:
            lo = hi = i0
            while lo > 0 and dist[lo - 1] <= tolerance:
                lo -= 1
            while hi < len(psi) - 1 and dist[hi + 1] <= tolerance:
                hi += 1
            cone = (float(psi[lo]), float(psi[hi]))
    theta_L = math.atan2(-SL[1], -SL[0])
    theta = np.arctan2(-S2, -S1)
    far = dist >= min_distance
    angle = float("nan")
    sides = []
    for side in (theta < theta_L, theta > theta_L):
        idx = np.flatnonzero(side & far)
        if len(idx) == 0:
            break
        j = idx[np.argmin(np.abs(theta[idx] - theta_L))]
        sides.append(np.array([S1[j], S2[j]]) - SL)
    if len(sides) == 2:
        u, v = sides
        angle = math.degrees(math.acos(np.clip(u @ v / (np.hypot(*u) * np.hypot(*v)), -1.0, 1.0)))
    return Vertex(cone, angle, tolerance, min_distance)


def settings_with(settings: ProbeSettings = ProbeSettings(), **changes) -> ProbeSettings:
    return validate_settings(replace(settings, **changes))
