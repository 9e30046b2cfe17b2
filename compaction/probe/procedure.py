"""Finite-element yield surface of a precompact by probing (Secs. 4.3, 4.5 and 6).

The paper's procedure (Sec. 4.3): "The unit cell ... was first compacted to the required
relative density, and then unloaded elastically to almost zero macroscopic stress. The
limit yield surface of the compact at this relative density was determined by reloading
the compact along various stress and strain paths until it yields; the values of the
macroscopic stresses Sigma1 and Sigma2 at limit yield are used. The reloading paths
comprise the proportional stress path of unconstrained uniaxial compression, and a number
of proportional strain paths dE1 = dE2 tan(psi)." Sec. 6 applies it to closed-die
precompacts, Sec. 4.5 (Fig. 13) to Stage II.

Every stage drives the cell with the compaction driver's pieces (``simulation.UnitCell``,
``simulation.advance`` along a ``strain_path.StrainPath``, ``UnitCell.measure`` for
Eqs. 2-6), step by step (``probe_yield_surface`` does them all):

1. ``precompact``: the cell is compacted along the scene's path to its target (Secs.
   2.1, 5). The probes break the y = x symmetry, so they need the quarter cell; on the
   hydrostatic path the compaction and the unloading run on the eighth cell all the same
   (half the unknowns), and ``quarter_cell`` hands that state, with its mirror image,
   to a quarter cell made of the eighth cell's mesh and its mirror image.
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
   starts from it by ``restore``; the precompaction runs once (under MPI with several
   groups of ranks, once for all of them: ``model.handoff``). A hydrostatic precompact
   is symmetric about y = x, so the probe at 90 - psi is the mirror image of the probe
   at psi (indices 1 and 2 swapped: ``settings.mirror_sources``, ``mirrored_probe``); of
   each such pair only the probe below 45 deg runs (``ProbeSettings.mirror``; the
   default angles are 8 pairs and 45 deg, so 9 of 17 probes run).
4. ``reload``: from the unloaded plate positions b_u the plates follow the proportional
   strain path dE1 = dE2 tan(psi), E_i - E_iu = -t (sin psi, cos psi), t >= 0. For
   0 <= psi <= 90 both plates advance (or one stands still); for psi < 0 plate 1
   retracts (psi > 90: plate 2), and once it retracts faster than the material spreads
   sideways its contact opens and the probe is the paper's unconstrained uniaxial
   compression, Sigma1 = 0 exactly (the contacts carry no tension). The defaults
   psi = -60 and 150 deg do that from the first increment (|tan psi| > 1 > a_i / b_j,
   the sideways spread rate of the opposing-contact mechanism D).
5. ``criterion.limit_yield``: the limit yield point of a probe is the macroscopic stress
   where the tangent stiffness |dSigma / dt| (interpolated between increments) falls below
   ``tangent_fraction`` (default 0.02) times its largest value on that probe (the
   elastic stiffness, reached once the contacts have closed again). Why this and not a
   plastic-strain offset: the elastic reloading is not linear (the sprung-back contacts
   re-flatten, so the stiffness rises from about half to its full value on the way up),
   so an offset from an elastic line counts that re-flattening as plastic strain; the
   tangent only ever rises during elastic reloading and drops by two to three orders of
   magnitude at limit yield (measured at D = 0.80: about 4000 sigma_Y elastic, 1 to 40
   sigma_Y after yield, the latter from geometric hardening as the probe keeps
   densifying), so any fraction between about 0.01 and 0.05 picks the same knee. Each
   probe runs to the point for half the fraction, so the points for half and twice the
   fraction come from the same run and their spread is recorded as the sensitivity of
   the surface to this choice. It stops there: ``extra_strain`` (default 0) lets it go
   further, for the flow past yield, which the points do not need.

Output (``store.SurfaceStore``): ``yield_surface.h5`` and ``yield_points.csv``. A probe
whose solve fails is recorded as failed with its reason and the others go on.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from compaction.compat import MPI, software_versions
from compaction.faults import check_writable_on
from compaction.model.handoff import hand_over, localise, mirrored_across_diagonal
from compaction.probe.criterion import YieldPoint, limit_yield, tangents
from compaction.probe.settings import ProbeSettings, mirror_sources, probe_scene, validate_settings
from compaction.probe.store import SurfaceStore, points_table
from compaction.scene import Scene, scene_to_toml, validate, with_changes
from compaction.simulation import UnitCell, advance, step_control
from compaction.solver.stepping import SolveFailure, StepControl
from compaction.strain_path import StrainPath, compaction_path


class ProbeFailure(RuntimeError):
    """The precompaction, the unloading or a probe did not get where it was going."""


def _stress(row: dict) -> np.ndarray:
    return np.array([row["Sigma1"], row["Sigma2"]])


# --------------------------------------------------------------------------- 1. precompact


@dataclass
class Precompact:
    cell: UnitCell | None  # the eighth or quarter cell at the loaded state (None once handed over)
    rows: list  # the loading history, one row per increment (UnitCell.measure)
    wall_time: float

    @property
    def loaded(self) -> dict:
        return self.rows[-1]


def on_eighth_cell(scene: Scene) -> bool:
    """Whether the precompaction runs on the eighth cell: when the scene's own run would
    (the hydrostatic path, mesh.cell "auto" or "eighth"). The probes then use the quarter
    cell made of that eighth cell and its mirror image (``quarter_cell``)."""
    return validate(scene).uses_eighth_cell


def precompact(scene: Scene, comm=MPI.COMM_WORLD, eighth: bool | None = None) -> Precompact:
    """Compact the unit cell along the scene's path to its target (Secs. 2.1, 5): the
    eighth cell if ``eighth`` (default ``on_eighth_cell``: half the unknowns, as the
    hydrostatic state is symmetric about y = x), else the quarter cell."""
    t0 = time.perf_counter()
    eighth = on_eighth_cell(scene) if eighth is None else eighth
    scene = with_changes(scene, mesh={"cell": "eighth"}) if eighth else probe_scene(scene)
    cell = UnitCell(scene, comm)
    path, t_end = compaction_path(scene)
    rows = []
    try:
        advance(cell, path, t_end, step_control(scene), lambda inc: rows.append(cell.measure(path, inc.t)))
    except SolveFailure as err:
        cell.destroy()
        raise ProbeFailure(f"precompaction failed: {err}") from err
    return Precompact(cell, rows, time.perf_counter() - t0)


def quarter_cell(pre: Precompact | None, scene: Scene, eighth: bool, world, comm) -> UnitCell:
    """The quarter cell at the precompacted state, on ``comm`` (collective on ``world``).

    ``pre``'s cell lives on the first ranks of ``world`` (None on the others; it is
    destroyed here). Its state is handed over by original cell index (``model.handoff``)
    to a new quarter cell on ``comm``: the gmsh quarter cell, or, after an eighth-cell
    precompaction (``eighth``), ``mesh.mirrored_quarter_cell`` carrying the state and its
    mirror image.
    """
    from compaction.mesh import mirrored_quarter_cell

    quarter_scene = probe_scene(scene)
    source = pre.cell if pre is not None else None
    if source is not None and source.eighth != eighth:
        raise ValueError("the precompacted cell is not the one said")
    state = hand_over(source.problem if source else None, source.problem.checkpoint() if source else None,
                      source.problem.mesh.comm if source else None, world)
    m = quarter_scene.mesh
    cell_mesh = mirrored_quarter_cell(m.radius, m.size, m.contact_ratio, m.order, comm) if eighth else None
    cell = UnitCell(quarter_scene, comm, cell_mesh)
    if eighth:
        state = mirrored_across_diagonal(state, cell.problem)
    cell.problem.restore(localise(cell.problem, state))
    if source is not None:
        source.destroy()
        pre.cell = None
    return cell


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


def unload(cell: UnitCell, settings: ProbeSettings = ProbeSettings()) -> Unloaded:
    """Move the plates back until Sigma = unload_fraction * Sigma_loaded (Sec. 4.3).

    Unknowns e = ln(b / b_loaded) >= 0 (the retraction strains). The starting Jacobian
    dSigma/de is measured by elastic trials (one plate at a time, by a tenth of the
    matrix yield strain); then Broyden's secant updates. A trial that opens a contact
    (its force is exactly zero, where the map has no slope) is pulled back halfway to the
    last good point. Leaves the problem at the unloaded state.

    On the eighth cell (a hydrostatic precompact, symmetric about y = x) the plates
    retract together, e1 = e2, and the iteration is the same on the one unknown (the
    stiffness stored is then the 1 x 1 dSigma1/de along e1 = e2).

    Each trial unloads in three equal steps, whatever the Newton iterations: a step
    length that followed the iteration counts would let round-off (which can change a
    count by one) change the path, and with reverse yielding at the contact edges the
    end state with it (measured: 1.5e-5 sigma_Y between 1 and 2 ranks).
    """
    t0 = time.perf_counter()
    problem = cell.problem
    loaded = problem.checkpoint()
    bL = np.array(cell.plate_positions())
    SL = _stress(cell.measure(StrainPath.between(cell.R0, bL, (0.0, 0.0)), 0.0))
    if np.any(SL >= 0):
        raise ProbeFailure(f"the loaded state has an open contact (Sigma = {SL}); nothing to unload")
    n = 1 if cell.eighth else 2
    target = settings.unload_fraction * SL[:n]
    tol = settings.unload_tolerance * np.abs(SL).max()
    third = 1.0 / 3.0
    control = StepControl(initial=third, maximum=third, minimum=1e-4, grow=1.0, easy_iterations=0)

    def trial(e):
        problem.restore(loaded)
        path = StrainPath.between(cell.R0, bL, np.resize(e, 2))
        try:
            t = advance(cell, path, 1.0, control)
        except SolveFailure as err:
            raise ProbeFailure(f"unloading to retraction {np.resize(e, 2)} failed: {err}") from err
        return _stress(cell.measure(path, t))

    delta = 0.1 * cell.scene.material.yield_strain
    J = np.column_stack([(trial(delta * np.eye(n)[i])[:n] - SL[:n]) / delta for i in range(n)])
    e, S, S_full, trials = np.zeros(n), SL[:n].copy(), SL, n
    while True:
        if np.all(np.abs(S - target) <= tol):
            break
        if trials >= settings.unload_max_trials:
            raise ProbeFailure(f"unloading did not reach Sigma = {target} within {tol:.3g} in "
                               f"{trials} trials (last Sigma = {S}, retraction {e})")
        step = np.linalg.solve(J, target - S)
        while True:
            e_new = np.maximum(e + step, 0.0)
            S_full = trial(e_new)
            S_new = S_full[:n]
            trials += 1
            if np.all(S_full < 0) or trials >= settings.unload_max_trials:
                break
            step *= 0.5  # a contact opened: no slope there, come back halfway
        de, dS = e_new - e, S_new - S
        if de @ de > 0:
            J = J + np.outer(dS - J @ de, de) / (de @ de)
        e, S = e_new, S_new
    return Unloaded(bL, SL, np.array(cell.plate_positions()), S_full, trials, J, time.perf_counter() - t0)


# --------------------------------------------------------------------------- 4-5. reload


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
    mirror_of: float | None = None  # the probe this one is the mirror image of (not run itself)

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


def _probe_row(cell: UnitCell, path: StrainPath, t: float, iterations: int, cutbacks: int) -> dict:
    row = cell.measure(path, t)
    row["t"] = row.pop("lam")  # the probe strain along the reloading path
    return dict(row, newton_iterations=iterations, cutbacks=cutbacks)


def reload(cell: UnitCell, start, b_unloaded, psi: float, settings: ProbeSettings = ProbeSettings()) -> ProbeResult:
    """Restore ``start`` and reload along dE1 = dE2 tan(psi) until limit yield (Sec. 4.3).

    The probe goes on to the point of tangent_fraction / 2 (so the points of half and twice
    the fraction are known), and past it by ``extra_strain``, or fails at t = max_strain.
    """
    t0 = time.perf_counter()
    cell.problem.restore(start)
    path = StrainPath.proportional(psi, cell.R0, origin=tuple(b_unloaded))
    rows = [_probe_row(cell, path, 0.0, 0, 0)]
    fraction = settings.tangent_fraction
    state = {"its": 0, "stop_at": None}

    def on_increment(inc):
        rows.append(_probe_row(cell, path, inc.t, inc.result.iterations, inc.cutbacks))
        state["its"] += inc.result.iterations
        if state["stop_at"] is None:
            low = limit_yield([r["t"] for r in rows], [r["Sigma1"] for r in rows],
                              [r["Sigma2"] for r in rows], 0.5 * fraction)
            if low is not None:
                state["stop_at"] = low.t + settings.extra_strain
        return state["stop_at"] is not None and inc.t >= state["stop_at"] - 1e-15

    control = StepControl(settings.initial_increment, settings.max_increment, 1e-10,
                          grow=1.5, cut=0.5, easy_iterations=6)
    status, reason = "done", None
    try:
        advance(cell, path, settings.max_strain, control, on_increment)
    except SolveFailure as err:
        status, reason = "failed", str(err)
    hist = {c: np.array([r[c] for r in rows], dtype=float) for c in rows[0]}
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


def _swapped(name: str) -> str:
    """The column of the other index: Sigma1 <-> Sigma2, a1_nodes <-> a2_nodes, E1 <-> E2."""
    return name.translate(str.maketrans("12", "21"))


def mirrored_probe(p: ProbeResult, psi: float) -> ProbeResult:
    """The probe at ``psi`` = 90 - p.psi on a precompact symmetric about y = x, as the
    mirror image of ``p`` (``settings.mirror_sources``): every pair of columns with
    indices 1 and 2 swapped (Sigma1 <-> Sigma2, E1 <-> E2, b, F, a, p), the rest (t, D,
    Sigma_m, the tangent, the Newton counts) as they are. It takes no time of its own."""
    if abs(psi - (90.0 - p.psi)) > 1e-9:
        raise ValueError(f"psi = {psi} is not the mirror image of psi = {p.psi}")
    hist = {(_swapped(c) if _swapped(c) in p.history else c): v for c, v in p.history.items()}

    def swap(y):
        return None if y is None else YieldPoint(y.Sigma2, y.Sigma1, y.t, y.index)

    reason = f"{p.reason} (as the probe at psi = {p.psi:g}, whose mirror image this is)" if p.reason else p.reason
    return ProbeResult(psi, p.status, reason, hist, swap(p.yield_point), swap(p.low), swap(p.high),
                       p.elastic_tangent, p.increments, p.newton_iterations, 0.0, mirror_of=p.psi)


def _failed_probe(psi: float, reason: str) -> ProbeResult:
    empty = {c: np.zeros(0) for c in ("t", "E1", "E2", "b1", "b2", "F1", "F2", "a1", "a2", "Sigma1", "Sigma2",
                                      "tangent", "newton_iterations", "cutbacks")}
    return ProbeResult(psi, "failed", reason, empty, None, None, None, math.nan, 0, 0, 0.0)


# --------------------------------------------------------------------------- the whole job

#: Most ranks the one precompaction of a multi-group probe runs on. The cell has 7-14
#: thousand unknowns: one case on 2 ranks ran at 63 % efficiency here (benchmarks/results/
#: sweep_scaling.md), and MUMPS plus the gathered contact measures stop gaining after a
#: few ranks, so more would only add communication (not measured beyond 2 ranks).
MAX_PRECOMPACTION_RANKS = 4


def precompaction_ranks(size: int) -> int:
    """Ranks the shared precompaction of a job of ``size`` ranks runs on."""
    return min(size, MAX_PRECOMPACTION_RANKS)


def probe_order(angles) -> list[float]:
    """The probes longest expected first, for the groups' shared list: the farther psi is
    from the hydrostatic direction 45 deg, the longer the path to yield (on the default
    hydrostatic precompact: 41 increments at psi = -60 and 150, 15 at 45)."""
    return sorted(angles, key=lambda psi: -abs(psi - 45.0))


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
        return points_table(self.probes)


def _probe_line(d: dict) -> str:
    """One probe's log line, from ``_probe_note`` (the same for every group's probes)."""
    psi = d["psi"]
    group = f" (group {d['group']})" if d.get("groups", 1) > 1 else ""
    if d["status"] == "done":
        return (f"psi = {psi:7.2f}: yield at Sigma = ({d['Sigma1']:.4f}, {d['Sigma2']:.4f}), t = {d['t']:.2e}, "
                f"{d['increments']} increments, {d['wall_time']:.1f} s, sensitivity {d['sensitivity']:.2%}{group}")
    return f"psi = {psi:7.2f}: FAILED: {d['reason']}{group}"


def _probe_note(p: ProbeResult, group: int, groups: int) -> dict:
    y = p.yield_point
    return {"psi": p.psi, "status": p.status, "reason": p.reason or "", "group": group, "groups": groups,
            "Sigma1": y.Sigma1 if y else math.nan, "Sigma2": y.Sigma2 if y else math.nan, "t": y.t if y else math.nan,
            "increments": p.increments, "wall_time": p.wall_time, "sensitivity": p.sensitivity}


def probe_yield_surface(scene: Scene, out: str | Path, settings: ProbeSettings = ProbeSettings(),
                        comm=MPI.COMM_WORLD, log=None, ranks_per_probe: int | None = None) -> SurfaceResult:
    """Precompact, unload, checkpoint, then reload along every angle (Secs. 4.3, 6).

    Writes ``out/yield_surface.h5`` and ``out/yield_points.csv`` (see ``store``); returns
    the results (the same probes, in the order of ``settings.angles``, on every rank).
    ``log(str)`` (rank 0) hears about each stage.

    Under MPI the ranks are split into groups of ``ranks_per_probe`` (a divisor of
    comm.size; default ``workshare.default_group_size``: 1 when there are at least as
    many angles as ranks). With more than one group, the precompaction runs once,
    distributed over the first ``precompaction_ranks(comm.size)`` ranks, and so does the
    unloading; the unloaded state is handed to every group (``quarter_cell``,
    ``model.handoff``: by original cell index, so it fits the group's own partition of the
    same mesh), and each group builds its own cell and restores that state. On the
    hydrostatic path the precompaction runs on the eighth cell and the probes on the
    mirrored quarter cell (``mesh.mirrored_quarter_cell``), serially too, and the probes
    that are mirror images of others (``settings.mirror_sources``) are not run but made
    from their sources (``mirrored_probe``) and written beside them. The groups then
    take the probes from a shared list (``workshare.Board``, longest expected first:
    ``probe_order``), each as soon as it is free. Rank 0 writes the file: the
    precompaction, the unloading and its own probes as they finish, the other groups'
    probes (sent by MPI) at the end.
    """
    from compaction import workshare
    from compaction.probe.store import group_name

    t_start = time.perf_counter()
    eighth = on_eighth_cell(scene)  # of the scene as given (probe_scene makes it the quarter's)
    scene = probe_scene(validate(scene))
    settings = validate_settings(settings)
    # a hydrostatic precompact is symmetric about y = x: the probe at 90 - psi is the mirror
    # image of the one at psi (``mirror_sources``), so only one of each pair runs
    images = mirror_sources(settings.angles) if (eighth and settings.mirror) else {}
    runs = [psi for psi in settings.angles if psi not in images]
    r = workshare.default_group_size(comm.size, len(runs)) if ranks_per_probe is None else ranks_per_probe
    workshare.check_group_size(r, comm.size, "--ranks-per-probe")
    say = (lambda msg: log(msg)) if (log is not None and comm.rank == 0) else (lambda msg: None)
    out = Path(out)
    check_writable_on(comm, out)
    if comm.rank == 0:
        (out / "scene.toml").write_text(scene_to_toml(scene))
    store = SurfaceStore(out, comm, {"scene": scene_to_toml(scene), "settings": asdict(settings),
                                     "software": software_versions(), "mpi_ranks": comm.size,
                                     "ranks_per_probe": r})
    layout = workshare.split(comm, r)
    names = [group_name(psi) for psi in settings.angles]
    angle = dict(zip(names, settings.angles))
    board = workshare.Board.create(comm, out, [group_name(psi) for psi in probe_order(runs)], clean=True)
    image_of = {source: image for image, source in images.items()}

    def with_image(p: ProbeResult) -> list[ProbeResult]:
        return [p] + ([mirrored_probe(p, image_of[p.psi])] if p.psi in image_of else [])
    # the probes' cell is a new one when the precompaction ran on the eighth cell or on
    # other ranks than a group's: the state is handed over (``quarter_cell``)
    handed = layout.count > 1 or eighth
    k = precompaction_ranks(comm.size) if layout.count > 1 else comm.size
    if layout.count > 1:
        say(f"{len(names)} probes on {layout.count} groups of {r} rank{'s' * (r != 1)}; the precompaction "
            f"runs once on {k} rank{'s' * (k != 1)} and is handed to each group")
    pre_comm = comm if k == comm.size else comm.Split(0 if comm.rank < k else MPI.UNDEFINED, comm.rank)
    result = SurfaceResult(scene, settings, None, None)
    pre, cell = None, None
    try:
        failure, un = None, None
        if pre_comm != MPI.COMM_NULL:
            try:
                pre = precompact(scene, pre_comm, eighth)
                store.precompact(pre.rows, {"wall_time": pre.wall_time, "psi": scene.psi,
                                            "cell": "eighth" if eighth else "quarter"})
                L = pre.loaded
                say(f"precompacted the {'eighth' if eighth else 'quarter'} cell to D = {L['D']:.4f}: "
                    f"Sigma = ({L['Sigma1']:.4f}, {L['Sigma2']:.4f}) in {pre.wall_time:.1f} s")
                un = unload(pre.cell, settings)
                store.unload(un)
                say(f"unloaded to Sigma = ({un.Sigma[0]:.4f}, {un.Sigma[1]:.4f}) in {un.trials} trials, "
                    f"{un.wall_time:.1f} s")
            except ProbeFailure as err:
                failure = str(err)
        if pre_comm != comm:  # one precompaction, so one verdict, from rank 0
            failure, rows, wall, un = comm.bcast(
                (failure, pre.rows if pre else None, pre.wall_time if pre else 0.0, un) if comm.rank == 0 else None)
            if pre is None and rows is not None:
                pre = Precompact(None, rows, wall)
        if failure is None:
            if handed:
                t0 = time.perf_counter()
                cell = quarter_cell(pre, scene, eighth, comm, layout.comm)
                say(f"handed the unloaded state to {layout.count} group{'s' * (layout.count != 1)}"
                    f"{' on the mirrored quarter cell' if eighth else ''} in {time.perf_counter() - t0:.1f} s")
            else:
                cell = pre.cell
        result.precompact, result.unloaded = pre, un
        if failure is not None:
            result.failure = failure
            say(f"FAILED: {failure}")
        else:
            start = cell.problem.checkpoint()
            mine, shown = {}, set()

            def show_others():
                for name, (state, note) in board.state(shown).items():
                    if state == "finished" and name not in shown:
                        shown.add(name)
                        say(_probe_line(note))

            while True:
                name = board.claim(layout.index) if layout.leader else None
                name = layout.comm.bcast(name, root=0) if layout.size > 1 else name
                if name is None:
                    break
                psi = angle[name]
                try:
                    p = reload(cell, start, un.b, psi, settings)
                except Exception as err:  # anything else: record it, go on with the others
                    p = _failed_probe(psi, f"{type(err).__name__}: {err}")
                if layout.leader:
                    mine[name] = p
                    board.finish(name, _probe_note(p, layout.index, layout.count))
                if comm.rank == 0:
                    for q in with_image(p):  # as it goes: an interrupted job keeps rank 0's probes
                        store.probe(q)
                    show_others()
            workshare.idle_barrier(comm, poll=show_others if comm.rank == 0 else None)
            if comm.rank == 0:
                show_others()
            probes = workshare.gather_records(layout, mine)
            for image, source in images.items():
                probes[group_name(image)] = mirrored_probe(probes[group_name(source)], image)
            result.probes = [probes[name] for name in names]
            if comm.rank == 0:
                for name in names:
                    psi = angle[name]
                    if name not in mine and psi not in images:
                        for q in with_image(probes[name]):
                            store.probe(q)
                    if name not in shown and psi not in images:  # the board lagged (a shared filesystem's cache)
                        say(_probe_line(_probe_note(probes[name], -1, layout.count)))
                if images:
                    say(f"{len(images)} probes are mirror images, not run: "
                        + ", ".join(f"psi = {psi:g} of {images[psi]:g}" for psi in settings.angles if psi in images))
    finally:
        if cell is not None:
            cell.destroy()  # collective, in the same order on every rank of its communicator
        if pre is not None and pre.cell is not None and pre.cell is not cell:
            pre.cell.destroy()
        if pre is not None:
            pre.cell = None
        if pre_comm not in (comm, MPI.COMM_NULL):
            pre_comm.Free()
        layout.free()
    if comm.rank == 0:
        board.remove()
    result.wall_time = time.perf_counter() - t_start
    result.path = store.finish(result)
    return result
