#!/usr/bin/env bash
# Run the test suite the way both routes do: serially over tests/, then the tests marked
# `mpi` again under `mpiexec -n 2`. Used by `./dev test` (pip route) and by
# scripts/debian-chroot.sh (Debian route), so the two cannot drift apart.
#
#   PYTHON=python3 MPIEXEC="mpiexec --allow-run-as-root" scripts/run-tests.sh [pytest args]
#
# Extra arguments go to pytest in both legs. A marker expression given with -m EXPR is
# combined with the MPI leg's own: `-m "mpi and (EXPR)"`. The MPI leg runs only when at
# least one mpi-marked test is selected (pytest's "no tests collected", exit 5, is fine
# there then and only then); every other failure is propagated.
#
# The serial leg runs on PYTEST_WORKERS processes (default: all cores) with pytest-xdist when
# it is installed; tests/conftest.py keeps tests that share an FE run on one worker. It ends
# with pytest's list of the 25 slowest tests (--durations), so that a CI log says where
# its time went.
#
# Environment: PYTHON (default python3), MPIEXEC (default mpiexec), MPI_NP (default 2),
# MPI_TIMEOUT seconds for the MPI leg (default 1800; a rank that dies while the other
# waits in a collective would otherwise hang), TESTS_LABEL (printed with the summary).
set -uo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
PYTHON=${PYTHON:-python3}
MPIEXEC=${MPIEXEC:-mpiexec}
MPI_NP=${MPI_NP:-2}
MPI_TIMEOUT=${MPI_TIMEOUT:-1800}
label=${TESTS_LABEL:-tests}

# Split a user's -m EXPR out of the other arguments.
markexpr=""
args=()
while [ $# -gt 0 ]; do
    case "$1" in
        -m) markexpr=$2; shift 2 ;;
        -m*) markexpr=${1#-m}; shift ;;
        *) args+=("$1"); shift ;;
    esac
done
serial_m=()
mpi_expr="mpi"
if [ -n "$markexpr" ]; then
    serial_m=(-m "$markexpr")
    mpi_expr="mpi and ($markexpr)"
fi

xdist=()
workers=${PYTEST_WORKERS:-auto}
if [ "$workers" != 0 ] && [ "$workers" != 1 ] && "$PYTHON" -c "import xdist" >/dev/null 2>&1; then
    xdist=(-n "$workers" --dist loadgroup)
fi

# A command line, quoted so that it can be pasted.
quoted() { printf '%q ' "$@"; }

# ${args[@]+...}: bash < 4.4 treats an empty array as unset under `set -u`.
echo "== $label: serial: $(quoted "$PYTHON" -m pytest --durations=25 ${xdist[@]+"${xdist[@]}"} ${serial_m[@]+"${serial_m[@]}"} ${args[@]+"${args[@]}"})"
t0=$SECONDS
"$PYTHON" -m pytest --durations=25 ${xdist[@]+"${xdist[@]}"} ${serial_m[@]+"${serial_m[@]}"} ${args[@]+"${args[@]}"}
rc=$?
echo "== $label: serial leg exit $rc ($((SECONDS - t0)) s)"
if [ $rc -ne 0 ]; then
    exit $rc
fi

# Is any mpi-marked test selected? (collect-only: exit 0 yes, 5 no, else an error)
collect=$("$PYTHON" -m pytest --collect-only -q -p no:cacheprovider -m "$mpi_expr" \
    ${args[@]+"${args[@]}"} 2>&1)
crc=$?
if [ $crc -eq 5 ]; then
    echo "== $label: no mpi-marked tests selected (-m \"$mpi_expr\"); MPI leg skipped"
    exit 0
elif [ $crc -ne 0 ]; then
    echo "$collect"
    echo "== $label: collecting the mpi-marked tests failed (exit $crc)"
    exit $crc
fi

# OpenMPI hands the ranks a pty, so pytest would colour its report even into a log.
[ -t 1 ] || export PY_COLORS=0
logdir=$(mktemp -d "${TMPDIR:-/tmp}/compaction-mpi.XXXXXX")
trap 'rm -rf "$logdir"' EXIT
echo "== $label: MPI: $MPIEXEC $(quoted -n "$MPI_NP" "$PYTHON" -m pytest -m "$mpi_expr" ${args[@]+"${args[@]}"})"
echo "   (rank 0 prints; the other ranks' output is shown only if the leg fails)"
t0=$SECONDS
# shellcheck disable=SC2086  # MPIEXEC may carry flags
timeout -k 30 "$MPI_TIMEOUT" $MPIEXEC -n "$MPI_NP" \
    bash "$here/mpi-rank.sh" "$logdir" "$PYTHON" -m pytest -p no:cacheprovider \
    -m "$mpi_expr" ${args[@]+"${args[@]}"} </dev/null
rc=$?
echo "== $label: MPI leg exit $rc ($((SECONDS - t0)) s)"
if [ $rc -ne 0 ]; then
    [ $rc -eq 124 ] && echo "== $label: MPI leg timed out after $MPI_TIMEOUT s"
    for f in "$logdir"/rank*.log; do
        [ -e "$f" ] || continue
        echo "---- $(basename "$f" .log) (last 60 lines) ----"
        tail -n 60 "$f"
    done
fi
exit $rc
