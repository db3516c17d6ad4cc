#!/usr/bin/env python3
"""Sum the JUnit XML results of one test run: prints 'N passed, N failed, N skipped'.

``pytest.xml`` gives the unit tests. For rostest, each test node's own cases are in
``rosunit-<name>.xml``; the ``rostest-<file>.xml`` summary adds a failure when a test node
crashed or never reported (no rosunit cases, or a failed summary entry without a failed case),
and when a .test file ran no test at all (e.g. a required node died at start-up).
Exit 1 when anything failed, or when no test ran.

Before that line, where the run left them (tests/run_all.sh), one table of where the time went:
each suite's wall time and result from ``suites.tsv`` (name, seconds, result per line), sorted
by time, and the run's wall time (``wall_seconds``; without it, the sum: suites run beside
pytest overlap it); and for the simulated rostests, from ``rates/<suite>.json``
(tests/integration/nodes/stack_rates.py), the simulator's real-time factor (asked and achieved) and the
worst window of AMCL's share of scans, the follower's control rate and the merger's share.
"""
import argparse
import json
import pathlib
import sys
import xml.etree.ElementTree as ET


def cases(path):
    """[(name, outcome)] with outcome 'passed' | 'failed' | 'skipped'.

    A fixture that failed (setUpClass, a module's setup) has no testcase of its own: rosunit
    writes ``<testsuite errors="1" tests="0">``. Each error or failure a suite reports beyond
    its failed testcases counts as one failed 'fixture' case."""
    out = []
    for suite in ET.parse(path).getroot().iter("testsuite"):
        failed_cases = 0
        for case in suite.findall("testcase"):
            if case.find("failure") is not None or case.find("error") is not None:
                out.append((case.get("name", ""), "failed"))
                failed_cases += 1
            elif case.find("skipped") is not None:
                out.append((case.get("name", ""), "skipped"))
            else:
                out.append((case.get("name", ""), "passed"))
        reported = sum(int(suite.get(k) or 0) for k in ("errors", "failures"))
        out += [("fixture", "failed")] * max(0, reported - failed_cases)
    return out


def summarize(directory):
    directory = pathlib.Path(directory)
    counts = {"passed": 0, "failed": 0, "skipped": 0}
    problems = []

    def add(outcomes):
        for _, outcome in outcomes:
            counts[outcome] += 1

    def safe_cases(path):
        try:
            return cases(path)
        except ET.ParseError as exc:
            problems.append(f"{path}: unreadable results ({exc})")
            return [("unreadable", "failed")]

    pytest_xml = directory / "pytest.xml"
    if pytest_xml.exists():
        add(safe_cases(pytest_xml))
    unit = {p.stem[len("rosunit-"):]: safe_cases(p) for p in directory.rglob("rosunit-*.xml")}
    for name, outcomes in sorted(unit.items()):
        add(outcomes)
        if ("fixture", "failed") in outcomes:
            problems.append(f"rosunit-{name}.xml: a fixture failed (setUpClass): its tests never ran")
    for summary in sorted(directory.rglob("rostest-*.xml")):
        entries = safe_cases(summary)
        if not entries:
            counts["failed"] += 1
            problems.append(f"{summary.name}: ran no test (did a required node die at start-up?)")
        for name, outcome in entries:
            test_name = name[len("test"):] if name.startswith("test") else name
            own = unit.get(test_name, [])
            if outcome == "failed" and not any(o == "failed" for _, o in own):
                counts["failed"] += 1
                problems.append(f"{summary.name}: test node '{test_name}' crashed or did not report")
    return counts, problems


def read_suites(directory):
    """[(name, seconds, result)] from suites.tsv ([] without one)."""
    path = pathlib.Path(directory) / "suites.tsv"
    if not path.exists():
        return []
    rows = []
    for line in path.read_text(encoding="utf-8").splitlines():
        parts = line.split("\t")
        if len(parts) == 3:
            try:
                rows.append((parts[0], float(parts[1]), parts[2]))
            except ValueError:
                continue
    return rows


def worst(robots, key):
    values = [r[key] for r in robots.values() if r.get(key) is not None]
    return min(values) if values else None


def rates_columns(directory, suite):
    """(factor, amcl, follower, merger) texts for a suite ("" where not measured)."""
    path = pathlib.Path(directory) / "rates" / f"{suite}.json"
    try:
        rates = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return "", "", "", ""
    asked, achieved, robots = rates.get("asked_factor"), rates.get("achieved_factor"), rates.get("robots", {})
    factor = (f"{asked:g}x" if isinstance(asked, (int, float)) else "?") + (
        f" ({achieved:.2f})" if isinstance(achieved, (int, float)) else "")
    amcl, follower, merger = worst(robots, "amcl_worst"), worst(robots, "follower_worst_hz"), worst(robots, "merger_worst")
    return (factor, "" if amcl is None else f"{100 * amcl:.0f} %", "" if follower is None else f"{follower:.1f} Hz",
            "" if merger is None else f"{100 * merger:.0f} %")


def machine_speed(directory):
    """' (the machine: ...)' from speed_before / speed_after (s of a fixed Python loop), or ''."""
    seconds = []
    for name in ("speed_before", "speed_after"):
        try:
            seconds.append(float((pathlib.Path(directory) / name).read_text().strip()))
        except (OSError, ValueError):
            pass
    if not seconds:
        return ""
    return f"; a 5M-step Python loop took {' s, then '.join(f'{s:.2f}' for s in seconds)} s"


def suite_of(label):
    """'rostest fleet (beside pytest)' -> 'fleet' (the name its rates file has); 'pytest' -> 'pytest'."""
    words = label.split()
    return words[1] if words[0] == "rostest" and len(words) > 1 else words[0]


def time_table(directory):
    """The lines of the table (none without suites.tsv)."""
    suites = read_suites(directory)
    if not suites:
        return []
    head = ("suite", "result", "time", "sim factor (achieved)", "amcl", "follower", "merger")
    rows = [(name, result, f"{seconds:.0f} s", *rates_columns(directory, suite_of(name)))
            for name, seconds, result in sorted(suites, key=lambda r: -r[1])]
    try:
        total = float((pathlib.Path(directory) / "wall_seconds").read_text())
    except (OSError, ValueError):
        total = sum(r[1] for r in suites)
    rows.append(("total", "", f"{total:.0f} s", "", "", "", ""))
    widths = [max(len(str(r[i])) for r in [head] + rows) for i in range(len(head))]
    lines = [f"where the time went (rates: the worst 10 s of simulated time{machine_speed(directory)})"]
    for r in [head] + rows:
        lines.append("  ".join(str(v).ljust(w) for v, w in zip(r, widths)).rstrip())
    return lines


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("directory")
    args = p.parse_args()
    counts, problems = summarize(args.directory)
    for line in time_table(args.directory):
        print(line)
    for line in problems:
        print(f"junit_summary: {line}", file=sys.stderr)
    print(f"{counts['passed']} passed, {counts['failed']} failed, {counts['skipped']} skipped")
    return 1 if counts["failed"] or not (counts["passed"] + counts["failed"]) else 0


if __name__ == "__main__":
    sys.exit(main())
