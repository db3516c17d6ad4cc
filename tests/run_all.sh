#!/usr/bin/env bash
# Every test: pytest unit tests (in parallel, one worker per core; beside them, in a second lane,
# the rostests that measure no timing), then each other rostest .test file under tests/, one
# after another. Ends with a table of each suite's time and result (and, for
# the simulated rostests, whether the stack kept up with the simulator: tests/integration/nodes/stack_rates.py)
# and one line "N passed, N failed, N skipped" summing both; exits 1 on any failure.
#   tests/run_all.sh               everything (make test)
#   tests/run_all.sh --unit-only   the unit tests only, no ROS master (make test-quick)
#   tests/run_all.sh NAME...       the unit tests and only these rostests (e.g. e2e_scenario fleet)
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
results="$root/build/test_results"
unit_only=false
only=()
for arg in "$@"; do
  case "$arg" in
    --unit-only) unit_only=true ;;
    -h|--help) sed -n '2,8p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "run_all: unknown option $arg (see --help)" >&2; exit 2 ;;
    *) [ -e "$root/tests/integration/$arg.test" ] || { echo "run_all: no rostest tests/integration/$arg.test" >&2; exit 2; }
       only+=("$arg") ;;
  esac
done
rm -rf "$results" && mkdir -p "$results/rostest"
run_start=$(date +%s)
# how fast this machine is right now: shared machines are noisy, and every time below scales with it
speed() { /usr/bin/python3 -c '
import time
t, n = time.perf_counter(), 0
for i in range(5_000_000):
    n += i
print(f"{time.perf_counter() - t:.2f}")'; }
echo "machine: $(nproc) cores; a 5M-step Python loop took $(speed | tee "$results/speed_before") s"
export BIRS_RATES_DIR="$results/rates"
run() { "$root/tools/with_ros.sh" "$@"; }
# one line per suite for the closing table: name, wall seconds, result
record() { printf '%s\t%s\t%s\n' "$1" "$2" "$3" >> "$results/suites.tsv"; }

# The large floor (tests/integration/large_floor.test and tests/birs_planner/test_large_floor.py) is made at test time
# (3.5 MB, ~15 s), and again when its generator changed; the unit tests read the same file.
floor="$root/build/large_floor/large_floor.ifc"
data="$root/src/birs_planner/data"
if [ ! -e "$floor" ] || [ "$data/generate_large_floor.py" -nt "$floor" ] || [ "$data/ifc_floor.py" -nt "$floor" ]; then
  echo "== generating $floor"
  mkdir -p "$(dirname "$floor")"
  run python3 "$data/generate_large_floor.py" -o "$floor.tmp.ifc" > /dev/null && mv "$floor.tmp.ifc" "$floor"
fi
export BIRS_LARGE_FLOOR="$floor"

# one rostest: its log, its junit file, a line in suites.tsv; prints "ok (N s)" or "FAILED ..."
# after $3 (a prefix); returns 1 when it failed
rostest_one() {
  local t="$1" label="rostest $(basename "$1" .test)${2:+ ($2)}" prefix="$3" name start needs
  name="$(basename "$t" .test)"
  # a test on real data names it ("needs: ../shared/..." relative to the repo): skip it clearly without
  needs="$(grep -o 'needs: [^ ]*' "$t" | head -1 | cut -d' ' -f2)"
  if [ -n "$needs" ] && [ ! -e "$root/$needs" ]; then
    echo "${prefix}SKIPPED, shared data not available: $root/$needs"
    record "$label" 0 skipped
    return 0
  fi
  start=$(date +%s)
  if ! run rostest --results-base-dir="$results/rostest" --results-filename="rostest-$name.xml" birs_tests "$(basename "$t")" \
      > "$results/rostest-$name.log" 2>&1; then
    record "$label" $(( $(date +%s) - start )) FAILED
    echo "${prefix}FAILED ($(( $(date +%s) - start )) s), log: build/test_results/rostest-$name.log"
    # what failed and why: the unittest reports, dead nodes, each distinct error once
    /usr/bin/python3 "$root/tools/rostest_excerpt.py" "$results/rostest-$name.log" \
      --results "$(ls "$results"/rostest/*/rostest*-"$name".xml 2>/dev/null | head -1)" \
      --ros-log-dir "${ROS_HOME:-$root/build/ros_home}/log" | sed 's/^/   /'
    return 1
  fi
  record "$label" $(( $(date +%s) - start )) ok
  echo "${prefix}ok ($(( $(date +%s) - start )) s)"
}

# the rostests to run: all, or those named on the command line; a file that measures no timing
# says "make test: beside pytest" and runs in a second lane while the unit tests run
beside=() alone=()
if ! $unit_only; then
  for t in "$root"/tests/integration/*.test; do
    [ -e "$t" ] || continue
    name="$(basename "$t" .test)"
    if [ ${#only[@]} -gt 0 ] && [[ ! " ${only[*]} " == *" $name "* ]]; then
      continue
    fi
    if grep -q "make test: beside pytest" "$t"; then beside+=("$t"); else alone+=("$t"); fi
  done
fi

rostest_rc=0
lane_pid=""
if [ ${#beside[@]} -gt 0 ]; then
  ( rc=0
    for t in "${beside[@]}"; do
      rostest_one "$t" "beside pytest" "== rostest $(basename "$t" .test) (beside pytest): " || rc=1
    done
    exit $rc ) &
  lane_pid=$!
fi

echo "== pytest"
start=$(date +%s)
# one worker per core (pytest-xdist), a test file per worker (its module fixtures made once); numpy's
# BLAS threads would only compete with the other worker
OPENBLAS_NUM_THREADS=1 run python3 -m pytest "$root/tests" -q -p no:cacheprovider -n auto --dist loadfile --durations=15 \
  --ignore="$root/tests/integration/nodes" -c "$root/pytest.ini" --rootdir="$root" \
  --junitxml="$results/pytest.xml" -o junit_family=xunit2
pytest_rc=$?
record pytest $(( $(date +%s) - start )) "$([ $pytest_rc -eq 0 ] && echo ok || echo FAILED)"
if [ -n "$lane_pid" ]; then
  wait "$lane_pid" || rostest_rc=1
fi

for t in "${alone[@]}"; do
  echo "== rostest $(basename "$t" .test)"
  rostest_one "$t" "" "   " || rostest_rc=1
done

speed > "$results/speed_after"
echo $(( $(date +%s) - run_start )) > "$results/wall_seconds"
run python3 "$root/tools/junit_summary.py" "$results"
summary_rc=$?
if [ $pytest_rc -ne 0 ] || [ $rostest_rc -ne 0 ] || [ $summary_rc -ne 0 ]; then
  exit 1
fi
