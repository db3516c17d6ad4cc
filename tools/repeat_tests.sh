#!/usr/bin/env bash
# Hunt flaky tests: run the whole suite (tests/run_all.sh, what make test runs) several times in
# a row, optionally with a busy loop pinned to one core beside it, as a busy developer machine
# has. Each run's results are kept in build/repeat/run-K/ (the junit files, the logs, the time
# table); the end prints one line per run and every test that failed in any of them.
#
#   tools/repeat_tests.sh [--runs N] [--hog-cpu CPU] [-- RUN_ALL_ARGS...]
#     --runs N       how many runs (default 5)
#     --hog-cpu CPU  a busy loop on core CPU (taskset) for the whole of every run
#   e.g. tools/repeat_tests.sh --runs 2 --hog-cpu 1
# Run `make setup` first (the suite runs as `make test` would, without the install step).
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
runs=5 hog_cpu="" extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --runs) runs="$2"; shift 2 ;;
    --hog-cpu) hog_cpu="$2"; shift 2 ;;
    --) shift; extra=("$@"); break ;;
    -h|--help) sed -n '2,12p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "repeat_tests: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done
[[ "$runs" =~ ^[1-9][0-9]*$ ]] || { echo "repeat_tests: --runs needs a whole number >= 1, got '$runs'" >&2; exit 2; }
if [ -n "$hog_cpu" ] && ! [[ "$hog_cpu" =~ ^[0-9]+$ && "$hog_cpu" -lt "$(nproc)" ]]; then
  echo "repeat_tests: --hog-cpu needs a core number below $(nproc), got '$hog_cpu'" >&2; exit 2
fi
[ -f "$root/devel/setup.bash" ] || { echo "repeat_tests: run 'make setup' first" >&2; exit 2; }

out="$root/build/repeat"
rm -rf "$out" && mkdir -p "$out"
hog_pid=""
stop_hog() { [ -n "$hog_pid" ] && kill "$hog_pid" 2>/dev/null; hog_pid=""; }
trap stop_hog EXIT
if [ -n "$hog_cpu" ]; then
  taskset -c "$hog_cpu" /usr/bin/python3 -c 'while True: pass' &
  hog_pid=$!
  echo "repeat_tests: busy loop on core $hog_cpu (pid $hog_pid) for every run"
fi

failed_runs=0
for k in $(seq 1 "$runs"); do
  start=$(date +%s)
  bash "$root/tests/run_all.sh" "${extra[@]}" > "$out/run-$k.log" 2>&1
  rc=$?
  cp -r "$root/build/test_results" "$out/run-$k"
  [ $rc -eq 0 ] || failed_runs=$((failed_runs + 1))
  echo "run $k: $([ $rc -eq 0 ] && echo passed || echo FAILED) in $(( $(date +%s) - start )) s: $(tail -1 "$out/run-$k.log")"
done

echo "== $((runs - failed_runs)) of $runs runs passed${hog_cpu:+ (busy loop on core $hog_cpu)}"
# every failed test case of every run, from the junit files
/usr/bin/python3 - "$out" <<'EOF'
import pathlib, sys, xml.etree.ElementTree as ET
for run in sorted(pathlib.Path(sys.argv[1]).glob("run-*/")):
    for xml in sorted(run.rglob("*.xml")):
        try:
            cases = ET.parse(xml).getroot().iter("testcase")
        except ET.ParseError:
            print(f"{run.name}: {xml.name}: unreadable")
            continue
        for case in cases:
            if case.find("failure") is not None or case.find("error") is not None:
                print(f"{run.name}: {xml.name}: {case.get('classname', '')}.{case.get('name', '')}")
EOF
[ $failed_runs -eq 0 ]
