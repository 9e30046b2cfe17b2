"""Command line: ``compaction run | sweep | probe``, every command's face in one place.

    compaction run                                   # the default scene (hydrostatic, N = 0, D = 0.95)
    compaction run demos/closed_die_N0.toml -o out/cd
    compaction run --path hydrostatic --N 0.2 --D 0.95 -o out/
    compaction run --path 30 --fields every:5       # psi = 30 deg, fields every 5th increment

    compaction sweep --set material.N=0,0.1,0.2,0.3 --set path.name=hydrostatic,closed-die -o out/sweep
    compaction sweep demos/sweep_hardening.toml     # a scene file with a [sweep] table

    compaction probe --D 0.85 -o out/probe          # FE yield surface of a hydrostatic precompact
    compaction probe demos/closed_die_N0.toml --D 0.8 --angles -60,0,30,45,60,90,150

    mpiexec -n 64 compaction sweep demos/sweep_hardening.toml --ranks-per-case 8   # 8 cases at a time
    compaction sweep demos/sweep_hardening.toml --shard 0/4     # job array: every 4th case from the 0th
    compaction sweep demos/sweep_hardening.toml --collect       # then the summary of all the shards

Exit codes: 0 done, 1 a run, case or probe did not complete, 2 bad input (named, with its
allowed range, before any work) or an output directory that cannot be written, 128 + the
signal number when SIGINT (130) or SIGTERM (143) stopped it (after the current increment,
with a one-line message saying where; the partial files are kept). dolfinx is imported
only once a command has work to do, so ``--help`` and input errors answer at once.
"""

from __future__ import annotations

import argparse
import sys

from compaction.faults import Interrupted, OutputError, check_writable
from compaction.scene import NAMED_PATHS, Scene, SceneError, edit, load_scene, validate


def _scene_edits(args) -> dict:
    """The scene options of the command line as dotted-name edits (``scene.edit``)."""
    edits = {}
    if args.path is not None:
        if args.path in NAMED_PATHS:
            edits.update({"path.name": args.path, "path.psi": None})
        else:
            try:
                psi = float(args.path)
            except ValueError:
                raise SceneError(f"--path {args.path!r}: give {list(NAMED_PATHS)} or psi in degrees") from None
            edits["path.psi"] = psi
    if args.D is not None:
        edits["path.target_density"] = args.D
    if args.E2 is not None:
        edits["path.target_E2"] = args.E2
    if args.N is not None:
        edits["material.N"] = args.N
    if args.mesh_size is not None:
        edits["mesh.size"] = args.mesh_size
    if getattr(args, "fields", None) is not None:
        spec = args.fields
        if spec == "none":
            edits["output.fields"] = "none"
        elif spec.startswith("every"):
            try:
                k = int(spec.split(":")[1]) if ":" in spec else 1
            except ValueError:
                raise SceneError(f"--fields {spec!r}: give none, every[:k] or densities D1,D2,...") from None
            edits.update({"output.fields": "every", "output.every": k})
        else:
            try:
                densities = tuple(float(d) for d in spec.split(","))
            except ValueError:
                raise SceneError(f"--fields {spec!r}: give none, every[:k] or densities D1,D2,...") from None
            edits.update({"output.fields": "densities", "output.densities": densities})
    if args.no_progress:
        edits["output.progress"] = False
    return edits


def _scene_from_args(args) -> Scene:
    from dataclasses import replace

    scene = load_scene(args.scene) if args.scene else Scene()
    edits = _scene_edits(args)
    scene = edit(scene, edits) if edits else validate(scene)
    if args.name:
        scene = replace(scene, name=args.name)
    return scene


def _add_scene_arguments(p, default_help: str) -> None:
    p.add_argument("scene", nargs="?", help=default_help)
    p.add_argument("--path", help="hydrostatic, closed-die, or psi in degrees")
    p.add_argument("--N", type=float, help="hardening exponent of Eq. 32, in [0, 1]")
    p.add_argument("--D", type=float, help="final relative density")
    p.add_argument("--E2", type=float, help="final macroscopic strain E2 (< 0), instead of --D")
    p.add_argument("--mesh-size", type=float, help="element size on the free surface / R0")
    p.add_argument("--name", help="a name for the run")
    p.add_argument("--no-progress", action="store_true")


def _float_list(text: str, name: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise SceneError(f"{name} = {text!r}: give comma-separated numbers, e.g. -60,0,45,90,150") from None
    return values


#: options whose value may start with "-" (argparse would take "-60,0" or "-1/2" for an option)
_SIGNED_OPTIONS = ("--angles", "--shard", "--ranks-per-case", "--ranks-per-probe")


def _join_angles(argv: list[str]) -> list[str]:
    """``--angles -60,0`` -> ``--angles=-60,0`` (and the other ``_SIGNED_OPTIONS``)."""
    out, i = [], 0
    while i < len(argv):
        if argv[i] in _SIGNED_OPTIONS and i + 1 < len(argv):
            out.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out


def _rank0() -> bool:
    # mpi4py alone (no dolfinx yet): the pip wheel's bootstrap loads mpi4py.MPI first too
    from mpi4py import MPI

    return MPI.COMM_WORLD.rank == 0


def _world_size() -> int:
    from mpi4py import MPI

    return MPI.COMM_WORLD.size


def _group_size(text: str | None, option: str, items: int) -> int:
    """--ranks-per-case / --ranks-per-probe: a divisor of the job's ranks (SceneError)."""
    from compaction import workshare

    size = _world_size()
    if text is None:
        return workshare.default_group_size(size, items)
    try:
        value = int(text)
    except ValueError:
        value = text
    return workshare.check_group_size(value, size, option)


def _writable(command: str, out) -> bool:
    """One line (the path and why) on stderr if ``out`` cannot be written; every rank
    checks for itself, so every rank stops alike without talking to the others."""
    try:
        check_writable(out)
    except OutputError as err:
        if _rank0():
            print(f"compaction {command}: {err}", file=sys.stderr)
        return False
    return True


def _interrupted(command: str, err: Interrupted) -> int:
    if _rank0():
        print(f"compaction {command}: {err}", file=sys.stderr)
    return err.exit_code


# --------------------------------------------------------------------------- run


def summary_line(result) -> str:
    """One line about a finished run (a ``RunResult``)."""
    f = result.final or {}
    state = "done" if result.complete else "FAILED"
    return (
        f"{state}: D = {f.get('D', float('nan')):.4f} after {result.increments} increments, "
        f"{result.mean_iterations:.1f} Newton iterations each (+{result.failed_iterations} in "
        f"{result.cutbacks} cut-back attempts), "
        f"{result.wall_time:.1f} s; Sigma_m/sigma_Y = {f.get('Sigma_m', float('nan')):.4f}, "
        f"a1/b1 = {f.get('a1', 0) / max(f.get('b1', 1), 1e-30):.4f} -> {result.history}"
    )


def _main_run(args) -> int:
    try:
        scene = _scene_from_args(args)
    except SceneError as err:
        print(f"compaction: bad scene: {err}", file=sys.stderr)
        return 2
    if not _writable("run", args.out):
        return 2
    from compaction.simulation import run

    try:
        result = run(scene, args.out)
    except Interrupted as err:
        return _interrupted("run", err)
    except OutputError as err:
        if _rank0():
            print(f"compaction run: {err}", file=sys.stderr)
        return 2
    if _rank0():
        print(summary_line(result))
        if not result.complete:
            print(result.failure, file=sys.stderr)
    return 0 if result.complete else 1


# --------------------------------------------------------------------------- sweep


def _main_sweep(args) -> int:
    from compaction import sweep

    try:
        if args.scene:
            base, axes = sweep.load_sweep(args.scene)
        else:
            base, axes = Scene(), {}
        axes = dict(axes)
        for text in args.sets or []:
            name, values = sweep.parse_set(text)
            axes.pop(name, None)  # --set replaces the file's axis (and goes last)
            axes[name] = values
        if args.no_progress:
            base = sweep.with_progress(base, False)
        cases = sweep.expand(base, axes)  # everything checked before anything runs
        shard = sweep.parse_shard(args.shard)
        if args.collect and shard is not None:
            raise SceneError("--collect gathers every shard: give the sweep's arguments without --shard")
        ranks = None if args.collect else _group_size(args.ranks_per_case, "--ranks-per-case",
                                                      len(sweep.shard_cases(cases, shard)))
    except SceneError as err:
        print(f"compaction sweep: bad sweep: {err}", file=sys.stderr)
        return 2
    if not _writable("sweep", args.out):
        return 2
    if args.collect:
        if not _rank0():
            return 0
        try:
            records = sweep.collect_sweep(base, axes, args.out)
        except SceneError as err:
            print(f"compaction sweep: bad sweep: {err}", file=sys.stderr)
            return 2
        return 0 if all(r.ok for r in records) else 1
    try:
        records = sweep.run_sweep(base, axes, args.out, retry_failed=args.retry_failed, ranks_per_case=ranks,
                                  shard=shard)
    except Interrupted as err:
        return _interrupted("sweep", err)
    return 0 if all(r.ok for r in records) else 1


# --------------------------------------------------------------------------- probe


def _probe_settings(args):
    from compaction.probe import ProbeSettings, validate_settings

    changes = {}
    if args.angles is not None:
        changes["angles"] = _float_list(args.angles, "probe.angles")
    if args.tangent_fraction is not None:
        changes["tangent_fraction"] = args.tangent_fraction
    if args.no_mirror:
        changes["mirror"] = False
    if args.unload_fraction is not None:
        changes["unload_fraction"] = args.unload_fraction
        if args.unload_fraction > 0:
            changes["unload_tolerance"] = min(ProbeSettings.unload_tolerance, 0.5 * args.unload_fraction)
    return validate_settings(ProbeSettings(**changes))


def _main_probe(args) -> int:
    try:
        scene = _scene_from_args(args)
        settings = _probe_settings(args)
        from compaction.probe import probe_scene

        probe_scene(scene)  # the square array only
        # the default (None) is the procedure's: it knows which probes are mirror images
        ranks = None if args.ranks_per_probe is None else _group_size(args.ranks_per_probe, "--ranks-per-probe", 0)
    except SceneError as err:
        print(f"compaction: bad probe: {err}", file=sys.stderr)
        return 2
    if not _writable("probe", args.out):
        return 2
    from compaction.probe import probe_yield_surface

    rank0 = _rank0()
    log = None if (args.no_progress or not rank0) else (lambda msg: print(msg, flush=True))
    try:
        result = probe_yield_surface(scene, args.out, settings, log=log, ranks_per_probe=ranks)
    except Interrupted as err:
        return _interrupted("probe", err)
    if rank0:
        done = sum(p.status == "done" for p in result.probes)
        state = "done" if result.complete else "FAILED"
        print(f"{state}: {done} of {len(settings.angles)} probes yielded, {result.wall_time:.1f} s -> {result.path}")
        if result.failure:
            print(result.failure, file=sys.stderr)
        for p in result.probes:
            if p.status != "done":
                print(f"psi = {p.psi:g}: {p.reason}", file=sys.stderr)
    return 0 if result.complete else 1


# --------------------------------------------------------------------------- export-inp


def _main_export_inp(args) -> int:
    try:
        scene = _scene_from_args(args)
    except SceneError as err:
        print(f"compaction: bad scene: {err}", file=sys.stderr)
        return 2
    from compaction.export.abaqus import write_inp

    try:
        deck = write_inp(scene, args.out, fields=args.frd_fields)
    except SceneError as err:  # ExportError included
        print(f"compaction export-inp: {err}", file=sys.stderr)
        return 2
    except OSError as err:
        print(f"compaction export-inp: cannot write {args.out}: {err.strerror or err}", file=sys.stderr)
        return 2
    print(f"wrote {deck.path} ({len(deck.mesh.nodes)} nodes, {len(deck.mesh.elements)} {deck.mesh.element_type}); run it with: cd {deck.path.parent} && ccx -i {deck.path.stem}")
    return 0


# --------------------------------------------------------------------------- parser


def _parser() -> argparse.ArgumentParser:
    from compaction.probe.settings import ANGLE_RANGE, DEFAULT_ANGLES, ProbeSettings

    parser = argparse.ArgumentParser(prog="compaction", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run one scene")
    _add_scene_arguments(run, "scene TOML file (default: built-in hydrostatic N = 0 to D = 0.95)")
    run.add_argument("--fields", help="none | every[:k] | D1,D2,... (field output for ParaView)")
    run.add_argument("-o", "--out", default="out/run", help="output directory (default out/run)")
    sweep = sub.add_parser(
        "sweep", help="run the Cartesian product of some scene fields' values (resumable)",
        description="Run every combination of the --set values (and of the file's [sweep] table) over the "
        "base scene, each case in OUT/<field=value__...>/; summary.csv and summary.json in OUT. Re-running "
        "skips the cases already complete. Exit code 1 if any case failed, 2 if the sweep is invalid.")
    sweep.add_argument("scene", nargs="?", help="base scene TOML, optionally with a [sweep] table "
                       "(default: the built-in scene)")
    sweep.add_argument("--set", dest="sets", action="append", default=[], metavar="FIELD=V1,V2,...",
                       help="a sweep axis, e.g. material.N=0,0.1,0.2 (repeatable; replaces the file's axis)")
    sweep.add_argument("--retry-failed", action=argparse.BooleanOptionalAction, default=True,
                       help="re-run cases that failed in an earlier run (default: yes)")
    sweep.add_argument("--no-progress", action="store_true", help="no progress bars")
    sweep.add_argument("--ranks-per-case", metavar="R", help="MPI ranks per case: the job's ranks are split "
                       "into groups of R, each running one case at a time, longest expected first; a divisor "
                       "of the number of ranks (default: 1 when there are at least as many cases as ranks, "
                       "else the smallest R that leaves no group without a case)")
    sweep.add_argument("--shard", metavar="I/N", help="run only every N-th case from the I-th (0 <= I < N), for "
                       "job arrays; the shards share OUT, each writes summary.shard-I-of-N.{csv,json}")
    sweep.add_argument("--collect", action="store_true", help="run nothing: write OUT/summary.{csv,json} from "
                       "what the cases' directories hold (after the shards of a job array; same arguments)")
    sweep.add_argument("-o", "--out", default="out/sweep", help="output directory (default out/sweep)")
    probe = sub.add_parser(
        "probe", help="FE yield surface of a precompact (Secs. 4.3, 6): compact, unload, reload along strain paths",
        description="Compact the quarter cell along the scene's path to its target, unload it elastically to "
        "almost zero stress, and reload it from there along each proportional strain path dE1 = dE2 tan(psi) "
        "until limit yield. Writes OUT/yield_surface.h5 (every probe's history and the yield points) and "
        "OUT/yield_points.csv. Exit code 1 if any probe failed, 2 if the input is invalid.")
    _add_scene_arguments(probe, "scene TOML file of the precompaction (default: built-in hydrostatic N = 0 "
                         "to D = 0.95; --D, --path etc. change it)")
    probe.add_argument("--angles", help=f"probe angles psi in degrees, comma-separated, each in "
                       f"[{ANGLE_RANGE[0]:g}, {ANGLE_RANGE[1]:g}]; psi < 0 (> 90) retracts plate 1 (2): "
                       f"uniaxial compression (default: {','.join(f'{a:g}' for a in DEFAULT_ANGLES)})")
    probe.add_argument("--tangent-fraction", type=float, help="limit yield where the tangent |dSigma/dt| falls "
                       f"below this fraction of the elastic one, in (0, 0.2] (default {ProbeSettings.tangent_fraction})")
    probe.add_argument("--unload-fraction", type=float, help="unload to this fraction of the loaded stresses, "
                       f"in (0, 0.2] (default {ProbeSettings.unload_fraction})")
    probe.add_argument("--no-mirror", action="store_true", help="run every probe, also those that are the "
                       "mirror image of another (psi and 90 - psi on a hydrostatic precompact, symmetric about "
                       "y = x; by default one of each pair runs and the other is its image)")
    probe.add_argument("--ranks-per-probe", metavar="R", help="MPI ranks per probe: the precompaction and "
                       "unloading run once (on up to 4 ranks), then groups of R ranks share out the probes; "
                       "a divisor of the number of ranks (default: 1 when there are at least as many probes "
                       "as ranks)")
    probe.add_argument("-o", "--out", default="out/probe", help="output directory (default out/probe)")
    export = sub.add_parser(
        "export-inp", help="write the scene's unit cell as an ABAQUS/CalculiX input deck (docs/peer_calculix.md)",
        description="Write the same unit cell, mesh, material (Eq. 32 tabulated), symmetry conditions and "
        "rigid-plate loading (gap elements per surface node) as an ABAQUS-format deck that CalculiX's "
        "`ccx -i NAME` runs. Needs gmsh and numpy only. Exit code 2 if the scene is invalid.")
    _add_scene_arguments(export, "scene TOML file (default: built-in hydrostatic N = 0 to D = 0.95)")
    export.add_argument("--frd-fields", action="store_true", help="also write U, RF, S, PEEQ to the .frd (for viewing)")
    export.add_argument("-o", "--out", default="out/ccx/cell.inp", help="deck path (default out/ccx/cell.inp)")
    return parser


def main(argv=None) -> int:
    args = _parser().parse_args(_join_angles(list(sys.argv[1:] if argv is None else argv)))
    try:
        return {"run": _main_run, "sweep": _main_sweep, "probe": _main_probe,
                "export-inp": _main_export_inp}[args.command](args)
    except KeyboardInterrupt:  # a signal before the handlers were in place (start-up, import)
        print(f"compaction {args.command}: interrupted; partial results, if any, are kept as *.partial.h5",
              file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
