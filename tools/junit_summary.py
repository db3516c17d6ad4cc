#!/usr/bin/env python3
"""Sum every JUnit XML file under a directory: prints 'N passed, N failed, N skipped'.

Exit 1 when anything failed or errored, or when no test ran at all.
"""
import argparse
import pathlib
import sys
import xml.etree.ElementTree as ET


def count(path):
    tests = failed = skipped = 0
    root = ET.parse(path).getroot()
    suites = [root] if root.tag == "testsuite" else root.iter("testsuite")
    for suite in suites:
        for case in suite.iter("testcase"):
            tests += 1
            if case.find("failure") is not None or case.find("error") is not None:
                failed += 1
            elif case.find("skipped") is not None:
                skipped += 1
        if not any(True for _ in suite.iter("testcase")):
            # rostest writes an empty suite with errors="1" when the test node never reported
            errors = int(suite.get("errors", 0)) + int(suite.get("failures", 0))
            tests += errors
            failed += errors
    return tests, failed, skipped


def main():
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("directory")
    args = p.parse_args()
    tests = failed = skipped = 0
    for f in sorted(pathlib.Path(args.directory).rglob("*.xml")):
        try:
            t, fl, s = count(f)
        except ET.ParseError as exc:
            print(f"junit_summary: {f}: unreadable ({exc})", file=sys.stderr)
            t, fl, s = 1, 1, 0
        tests, failed, skipped = tests + t, failed + fl, skipped + s
    passed = tests - failed - skipped
    print(f"{passed} passed, {failed} failed, {skipped} skipped")
    return 1 if failed or tests == 0 else 0


if __name__ == "__main__":
    sys.exit(main())
