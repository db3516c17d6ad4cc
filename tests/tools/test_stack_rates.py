"""The rate figures of tests/integration/nodes/stack_rates.py (did the stack keep up with a simulator run
faster than real time?) and the closing table of make test that shows them."""
import json
import subprocess
import sys

import pytest

from conftest import ROOT

sys.path.insert(0, str(ROOT / "tests" / "integration" / "nodes"))
import stack_rates  # noqa: E402


def ticks(start, stop, hz):
    n = int(round((stop - start) * hz))
    return [start + i / hz for i in range(n)]


def test_amcl_share_over_the_run_and_its_worst_window():
    scans = ticks(0.0, 30.0, 10.0)  # 300 scans
    dropped = set(scans[120:130])  # one second of them, in the second window
    processed = [t for t in scans if t not in dropped]
    whole, worst = stack_rates.share_in_windows(scans, processed, 10.0)
    assert whole == pytest.approx(290 / 300)
    assert worst == pytest.approx(0.9)
    assert stack_rates.share_in_windows([], processed, 10.0) == (None, None)


def test_merger_share_from_its_cumulative_counts():
    scans = ticks(0.0, 30.0, 10.0)
    # the merger reports once a second; it handled every scan but stalled from 12 s to 15 s
    samples = [(float(t), min(t, 12) * 10 + max(0, t - 15) * 10) for t in range(0, 31)]
    whole, worst = stack_rates.cumulative_share(scans, samples, 10.0)
    assert whole == pytest.approx(270 / 300, abs=0.01)
    assert worst == pytest.approx(0.7, abs=0.02)
    assert stack_rates.cumulative_share(scans, samples[:1], 10.0) == (None, None)


def test_follower_rate_ignores_stops_between_goals_but_not_a_slow_loop():
    commands = ticks(0.0, 20.0, 10.0) + ticks(30.0, 50.0, 5.0)  # a 10 s stop, then a loop at half rate
    mean, worst, gap = stack_rates.driving_rate(commands, 10.0)
    assert worst == pytest.approx(5.0, rel=0.02)
    assert 5.0 < mean < 10.0
    assert gap == pytest.approx(0.2)
    assert stack_rates.driving_rate([1.0], 10.0) == (None, None, None)


def test_summary_and_its_line():
    rates = stack_rates.RobotRates()
    rates.scans = ticks(0.0, 20.0, 10.0)
    rates.amcl = rates.scans[::2]
    rates.amcl_lag = [0.05] * len(rates.amcl)
    rates.commands = ticks(0.0, 20.0, 10.0)
    rates.merger = [(0.0, 0), (20.0, 200)]
    s = stack_rates.RobotRates.summary(rates, 10.0, 10.0)
    assert s["amcl_processed"] == pytest.approx(0.5) and s["merger_handled"] == pytest.approx(1.0)
    assert s["follower_share"] == pytest.approx(1.0)
    assert len(s["timeline"]) == 2 and s["timeline"][0][2] == pytest.approx(0.5)
    line = stack_rates.describe(s)
    assert "amcl 50 % of scans" in line and "follower 10.0 Hz" in line and "merger 100 %" in line


def test_make_test_prints_each_suite_by_time_with_its_rates(tmp_path):
    (tmp_path / "suites.tsv").write_text("pytest\t120\tok\nrostest e2e_scenario\t150\tok\nrostest sim\t6\tFAILED\n")
    (tmp_path / "rates").mkdir()
    (tmp_path / "rates" / "e2e_scenario.json").write_text(json.dumps({
        "asked_factor": 2.0, "achieved_factor": 1.97,
        "robots": {"": {"amcl_worst": 0.95, "follower_worst_hz": 9.7, "merger_worst": 0.9}}}))
    proc = subprocess.run([sys.executable, str(ROOT / "tools" / "junit_summary.py"), str(tmp_path)],
                          capture_output=True, text=True)
    lines = proc.stdout.splitlines()
    table = [line for line in lines if line.startswith(("pytest", "rostest", "total"))]
    assert [line.split()[0:2] for line in table] == [["rostest", "e2e_scenario"], ["pytest", "ok"],
                                                     ["rostest", "sim"], ["total", "276"]]
    assert "2x (1.97)" in table[0] and "95 %" in table[0] and "9.7 Hz" in table[0] and "90 %" in table[0]
    assert "FAILED" in table[2]
    assert lines[-1] == "0 passed, 0 failed, 0 skipped" and proc.returncode == 1  # no junit files: nothing ran


def test_a_respawned_merger_counting_from_zero_again_is_not_a_negative_share():
    scans = ticks(0.0, 20.0, 10.0)
    # 10 scans a second; killed at 10 s, back at 11 s counting from 0
    samples = [(float(t), 10 * t) for t in range(0, 11)] + [(float(t), 10 * (t - 11)) for t in range(11, 21)]
    whole, worst = stack_rates.cumulative_share(scans, samples, 10.0)
    assert whole == pytest.approx(190 / 200, abs=0.02)
    assert 0.85 < worst <= 1.0


def test_the_total_is_the_run_s_wall_time_when_suites_ran_side_by_side(tmp_path):
    (tmp_path / "suites.tsv").write_text("pytest\t120\tok\nrostest durable_writes (beside pytest)\t60\tok\n")
    (tmp_path / "wall_seconds").write_text("131\n")
    (tmp_path / "speed_before").write_text("0.61\n")
    (tmp_path / "rates").mkdir()
    (tmp_path / "rates" / "durable_writes.json").write_text(json.dumps({"asked_factor": None, "robots": {}}))
    proc = subprocess.run([sys.executable, str(ROOT / "tools" / "junit_summary.py"), str(tmp_path)],
                          capture_output=True, text=True)
    lines = proc.stdout.splitlines()
    assert "a 5M-step Python loop took 0.61 s" in lines[0]
    assert [line for line in lines if line.startswith("total")][0].split()[1] == "131"
    assert any(line.startswith("rostest durable_writes (beside pytest)  ok") for line in lines), lines
