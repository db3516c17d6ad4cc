#!/usr/bin/env bash
# Every test: pytest unit tests, then each rostest .test file under tests/.
# Ends with one line "N passed, N failed, N skipped" summing both; exits 1 on any failure.
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
results="$root/build/test_results"
rm -rf "$results" && mkdir -p "$results/rostest"
run() { "$root/tools/with_ros.sh" "$@"; }

echo "== pytest"
run python3 -m pytest "$root/tests" -q -p no:cacheprovider --ignore="$root/tests/nodes" -c "$root/pytest.ini" --rootdir="$root" --junitxml="$results/pytest.xml" -o junit_family=xunit2
pytest_rc=$?

# the large floor of tests/large_floor.test is made at test time (3.5 MB, ~15 s), and again
# when its generator changed
floor="$root/build/large_floor/large_floor.ifc"
data="$root/src/birs_planner/data"
if [ ! -e "$floor" ] || [ "$data/generate_large_floor.py" -nt "$floor" ] || [ "$data/ifc_floor.py" -nt "$floor" ]; then
  echo "== generating $floor"
  mkdir -p "$(dirname "$floor")"
  run python3 "$data/generate_large_floor.py" -o "$floor.tmp.ifc" > /dev/null && mv "$floor.tmp.ifc" "$floor"
fi

rostest_rc=0
for t in "$root"/tests/*.test; do
  [ -e "$t" ] || continue
  name="$(basename "$t" .test)"
  # a test on real data names it ("needs: ../shared/..." relative to the repo): skip it clearly without
  needs="$(grep -o 'needs: [^ ]*' "$t" | head -1 | cut -d' ' -f2)"
  if [ -n "$needs" ] && [ ! -e "$root/$needs" ]; then
    echo "== rostest $name: SKIPPED, shared data not available: $root/$needs"
    continue
  fi
  echo "== rostest $name"
  start=$(date +%s)
  if ! run rostest --results-base-dir="$results/rostest" --results-filename="rostest-$name.xml" birs_tests "$(basename "$t")" \
      > "$results/rostest-$name.log" 2>&1; then
    rostest_rc=1
    echo "   FAILED ($(( $(date +%s) - start )) s), log: build/test_results/rostest-$name.log"
    grep -E "FAIL|ERROR|Error|error:|AssertionError" "$results/rostest-$name.log" | grep -v "^\[ROSUNIT\]" | head -20 | sed 's/^/   | /'
    # what failed and why: the unittest report after each failure header (its message and traceback)
    grep -A14 -E "\]\[(FAILURE|ERROR)\]-+$" "$results/rostest-$name.log" | head -40 | sed 's/^/   > /'
  else
    echo "   ok ($(( $(date +%s) - start )) s)"
  fi
done

run python3 "$root/tools/junit_summary.py" "$results"
summary_rc=$?
if [ $pytest_rc -ne 0 ] || [ $rostest_rc -ne 0 ] || [ $summary_rc -ne 0 ]; then
  exit 1
fi
