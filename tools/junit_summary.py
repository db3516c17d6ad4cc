#!/usr/bin/env python3
"""Sum the JUnit XML results of one test run: prints 'N passed, N failed, N skipped'.

``pytest.xml`` gives the unit tests. For rostest, each test node's own cases are in
``rosunit-<name>.xml``; the ``rostest-<file>.xml`` summary adds a failure when a test node
crashed or never reported (no rosunit cases, or a failed summary entry without a failed case),
and when a .test file ran no test at all (e.g. a required node died at start-up).
Exit 1 when anything failed, or when no test ran.
"""
import argparse
import pathlib
import sys
import xml.etree.ElementTree as ET


def cases(path):
    """[(name, outcome)] with outcome 'passed' | 'failed' | 'skipped'."""
    out = []
    for case in ET.parse(path).getroot().iter("testcase"):
        if case.find("failure") is not None or case.find("error") is not None:
            out.append((case.get("name", ""), "failed"))
        elif case.find("skipped") is not None:
            out.append((case.get("name", ""), "skipped"))
        else:
            out.append((case.get("name", ""), "passed"))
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
    for outcomes in unit.values():
        add(outcomes)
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


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("directory")
    args = p.parse_args()
    counts, problems = summarize(args.directory)
    for line in problems:
        print(f"junit_summary: {line}", file=sys.stderr)
    print(f"{counts['passed']} passed, {counts['failed']} failed, {counts['skipped']} skipped")
    return 1 if counts["failed"] or not (counts["passed"] + counts["failed"]) else 0


if __name__ == "__main__":
    sys.exit(main())
