"""The closing 'N passed, N failed' line of make test: rostest summaries are not double counted,
and a .test file that ran nothing is a failure."""
import subprocess
import sys

from conftest import ROOT

CASE = '<testcase classname="c" name="{}"{}>'


def suite(*cases):
    body = "".join(CASE.format(n, ">" + extra + "</testcase>" if extra else " />") for n, extra in cases)
    return f'<?xml version="1.0"?><testsuite tests="{len(cases)}">{body}</testsuite>'


def run(tmp_path):
    proc = subprocess.run([sys.executable, str(ROOT / "tools" / "junit_summary.py"), str(tmp_path)],
                          capture_output=True, text=True)
    return proc.returncode, proc.stdout.strip().splitlines()[-1], proc.stderr


def test_counts_pytest_and_rosunit_cases_once(tmp_path):
    (tmp_path / "pytest.xml").write_text(suite(("a", ""), ("b", "<skipped/>"), ("c", "<failure/>")))
    r = tmp_path / "rostest" / "birs_tests"
    r.mkdir(parents=True)
    (r / "rosunit-planner.xml").write_text(suite(("t1", ""), ("t2", "")))
    (r / "rostest-planner.xml").write_text(suite(("testplanner", "")))
    assert run(tmp_path)[:2] == (1, "3 passed, 1 failed, 1 skipped")


def test_rostest_that_ran_nothing_fails(tmp_path):
    r = tmp_path / "rostest"
    r.mkdir()
    (r / "rostest-sim.xml").write_text(suite())
    code, line, err = run(tmp_path)
    assert (code, line) == (1, "0 passed, 1 failed, 0 skipped") and "ran no test" in err


def test_crashed_test_node_fails(tmp_path):
    r = tmp_path / "rostest"
    r.mkdir()
    (r / "rostest-x.xml").write_text(suite(("testx", "<error/>")))
    code, line, err = run(tmp_path)
    assert (code, line) == (1, "0 passed, 1 failed, 0 skipped") and "crashed" in err


def test_all_green(tmp_path):
    (tmp_path / "pytest.xml").write_text(suite(("a", "")))
    assert run(tmp_path)[:2] == (0, "1 passed, 0 failed, 0 skipped")


def test_failed_fixture_counts_as_a_failure(tmp_path):
    # what rosunit writes when setUpClass raises: no testcase, errors="1" (seen in CI: office_a
    # timed out waiting for the stack and the closing line said "0 failed")
    r = tmp_path / "rostest" / "birs_tests"
    r.mkdir(parents=True)
    (r / "rosunit-office_a_level_1.xml").write_text('<?xml version="1.0"?><testsuite errors="1" failures="0" tests="0"/>')
    (r / "rostest-office_a.xml").write_text(suite(("testoffice_a_level_1", "")))
    code, line, err = run(tmp_path)
    assert (code, line) == (1, "0 passed, 1 failed, 0 skipped") and "setUpClass" in err


def test_reported_failures_with_their_cases_count_once(tmp_path):
    (tmp_path / "pytest.xml").write_text(
        '<?xml version="1.0"?><testsuites><testsuite errors="1" failures="1" tests="3">'
        '<testcase name="a"><failure/></testcase><testcase name="b"><error/></testcase><testcase name="c"/>'
        '</testsuite></testsuites>')
    assert run(tmp_path)[:2] == (1, "1 passed, 2 failed, 0 skipped")
