"""tools/rostest_excerpt.py: a failed rostest's reason leads its excerpt, whatever spam follows."""
import subprocess
import sys

from conftest import ROOT

TOOL = str(ROOT / "tools" / "rostest_excerpt.py")


def excerpt(*args):
    proc = subprocess.run([sys.executable, TOOL, *map(str, args)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.splitlines()


def test_repeated_errors_come_once_with_a_count_after_fatal_ones(tmp_path):
    log = tmp_path / "rostest-x.log"
    log.write_text("".join(f"[ERROR] [17978903{i}.1, {i}.3]: amcl: no map yet on /semantic_map: scan ignored\n"
                           for i in range(50))
                   + "[WARN] [1.0, 2.0]: amcl: late: an update took 0.115 s\n"
                   + "[WARN] [1.0, 2.0]: amcl: late: an update took 0.131 s\n"
                   + "[FATAL] [1.0, 2.0]: map_server: Office.ifc: no storey\n"
                   + "\x1b[31m[map_server-1] process has died [pid 7, exit code 2]\x1b[0m\n")
    lines = excerpt(log)
    assert lines == ["| [map_server-1] process has died [pid 7, exit code 2]",
                     "| [FATAL] map_server: Office.ifc: no storey",
                     "| [ERROR] amcl: no map yet on /semantic_map: scan ignored (50 times)",
                     "| [WARN] amcl: late: an update took 0.115 s (2 times)"]


def test_a_failed_fixture_is_read_from_the_test_node_log_of_that_run(tmp_path):
    run_id = "684dbf54-fd8b-11f1-bc66-02fc00000001"
    (tmp_path / "rostest-x.log").write_text("SUMMARY\n * RESULT: FAIL\n * ERRORS: 1\n")
    results = tmp_path / "rostest-x.xml"
    results.write_text(f"<testsuite><system-out>[ROSTEST]setup[x.test] run_id[{run_id}] starting</system-out></testsuite>")
    logs = tmp_path / "log" / run_id
    logs.mkdir(parents=True)
    (logs / "check-3-stdout.log").write_text(
        "SUMMARY:\n * RESULT: FAIL\n * TESTS: 0\n * ERRORS: 1 [setUpClass (__main__.T): Traceback (most recent call last):\n"
        "RuntimeError: no tf map -> base_link after 240 s: the robot is not localized\n\n]\n * FAILURES: 0 []\n")
    (logs / "other-2-stdout.log").write_text(" * RESULT: SUCCESS\n")
    lines = excerpt(tmp_path / "rostest-x.log", "--results", results, "--ros-log-dir", tmp_path / "log")
    assert lines[0] == "> check-3-stdout.log:"
    assert any("no tf map -> base_link after 240 s" in line for line in lines)
    assert not any("other-2" in line for line in lines)
