#!/usr/bin/env python3
"""Why a rostest failed, in a few lines, from its log (tests/run_all.sh prints it under FAILED).

A CI log keeps only the end of the output, so the excerpt leads with what a reader needs: the
unittest report of each failed test or fixture, then nodes that died, then each distinct error
message once, with how often it came (a throttled message repeated 50 times would otherwise
hide everything else). A test node's own report (a setUpClass traceback is only there) is in its
``<name>-N-stdout.log`` under ``$ROS_HOME/log/<run id>/``; with ``--results`` (rostest's summary
XML, which names the run id) the reports of the failed test nodes of that run come first.
"""
import argparse
import collections
import os
import pathlib
import re
import sys

_ANSI = re.compile(r"\x1b\[[0-9;]*m")
_NUMBER = re.compile(r"[0-9]+(\.[0-9]+)?")
_RUN_ID = re.compile(r"run_id\[([0-9a-f-]+)\]")

#: A rosout line: "[ERROR] [1797890372.134104, 0.300000]: text" (wall, sim time).
_LEVELED = re.compile(r"^\[(FATAL|ERROR|WARN)\] \[[0-9., ]+\]: (.*)$")
_REPORT_HEADER = re.compile(r"\]\[(FAILURE|ERROR)\]-+$")
_SUMMARY_ENTRY = re.compile(r"^ \* (ERRORS|FAILURES): [1-9]")
_DEATH = re.compile(r"process has died|REQUIRED process|did not generate test results|Test Fixture Nodes .* failed")


def excerpt(lines, report_lines=40, distinct=12):
    out = []
    # 1. the unittest report after each failure header (its message and traceback)
    reports = []
    for i, line in enumerate(lines):
        if _REPORT_HEADER.search(line):
            reports.append(line)
            for follow in lines[i + 1:i + 16]:
                if _REPORT_HEADER.search(follow) or follow.startswith("-----"):
                    break
                reports.append(follow)
    out += ["> " + line for line in reports[:report_lines]]
    # 2. nodes that died or never reported
    deaths = [line for line in lines if _DEATH.search(line)]
    out += ["| " + line for line in dict.fromkeys(deaths)][:10]
    # 3. distinct errors (and fatal/warn when there is room), the first time each came, with a count
    counts = collections.Counter()
    first = {}
    for line in lines:
        m = _LEVELED.match(line)
        if m:  # the same message with other numbers in it is the same message
            key = (m.group(1), _NUMBER.sub("#", m.group(2)))
            counts[key] += 1
            first.setdefault(key, (len(first), m.group(2)))
    rank = {"FATAL": 0, "ERROR": 1, "WARN": 2}
    for key in sorted(first, key=lambda k: (rank[k[0]], first[k][0]))[:distinct]:
        times = f" ({counts[key]} times)" if counts[key] > 1 else ""
        out.append(f"| [{key[0]}] {first[key][1][:300]}{times}")
    return out


def read_lines(path):
    with open(path, encoding="utf-8", errors="replace") as f:
        return [_ANSI.sub("", line.rstrip("\n")) for line in f]


def failed_test_node_reports(results, ros_log_dir):
    """Lines of the rosunit reports of the test nodes that failed in the run ``results`` names."""
    try:
        match = _RUN_ID.search(pathlib.Path(results).read_text(encoding="utf-8", errors="replace"))
    except OSError:
        return []
    if not match:
        return []
    out = []
    for log in sorted((pathlib.Path(ros_log_dir) / match.group(1)).glob("*-stdout.log")):
        lines = read_lines(log)
        if any("RESULT: FAIL" in line for line in lines):
            out += [f"{log.name}:"] + summary_entries(lines)
    return out


def summary_entries(lines, limit=16):
    """rosunit's SUMMARY entries that name errors or failures, each with its traceback."""
    block = []
    for i, line in enumerate(lines):
        if _SUMMARY_ENTRY.match(line):
            block.append(line)
            for follow in lines[i + 1:i + limit]:
                if _SUMMARY_ENTRY.match(follow) or follow.startswith(" * FAILURES: 0"):
                    break
                block.append(follow)
    return block


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("log", help="a rostest log (build/test_results/rostest-<name>.log)")
    parser.add_argument("--results", help="rostest's summary XML of the same run (names its run id)")
    parser.add_argument("--ros-log-dir", default=os.path.join(os.environ.get("ROS_HOME", ""), "log"),
                        help="where the run's node logs are (default: $ROS_HOME/log)")
    args = parser.parse_args(argv)
    try:
        lines = read_lines(args.log)
    except OSError as exc:
        print(f"rostest_excerpt: {exc}", file=sys.stderr)
        return 2
    reports = failed_test_node_reports(args.results, args.ros_log_dir) if args.results else []
    for line in ["> " + r for r in reports] + excerpt(lines):
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
