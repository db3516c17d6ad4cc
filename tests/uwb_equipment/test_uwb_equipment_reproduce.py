"""The paper's UWB validation, simulated: the error model and the uwb_reproduce command."""
import json

import numpy as np
import pytest

from conftest import run_script
from uwb_equipment.reproduce import error_statistics, run_experiment
from uwb_equipment.simulation import PAPER_ANCHORS, PozyxNoise, simulated_survey


def test_a_simulated_survey_gives_70_spaced_positions_at_tag_height():
    positions, ranges = simulated_survey("id34", PAPER_ANCHORS["id34"], PozyxNoise(), np.random.default_rng(0))
    assert positions.shape == (70, 3) and ranges.shape == (70,)
    assert np.allclose(positions[:, 2], 0.78)
    gaps = np.linalg.norm(positions[:, None, :2] - positions[None, :, :2], axis=2) + np.eye(70)
    assert gaps.min() >= 0.10


def test_the_occluded_anchor_gets_positive_nlos_bias():
    noise = PozyxNoise(range_sigma=0.0, robot_offset_sigma=0.0, robot_jitter_sigma=0.0)
    rng = np.random.default_rng(1)
    excess = {}
    for anchor_id in ("id34", "id36"):
        positions, ranges = simulated_survey(anchor_id, PAPER_ANCHORS[anchor_id], noise, rng)
        excess[anchor_id] = ranges - np.linalg.norm(positions - PAPER_ANCHORS[anchor_id], axis=1)
    assert np.all(excess["id36"] >= -1e-12) and np.mean(excess["id36"] > 0) > 0.15
    assert np.mean(excess["id34"] > 0) < 0.1


def test_errors_are_of_the_papers_size_and_robot_error_dominates():
    stats = error_statistics(run_experiment(runs=10, seed=3))
    overall = stats["overall"]
    assert overall["detections"] == 40
    for axis in ("x", "y"):
        assert 0.05 < overall[axis]["mean"] < 0.2  # paper: 0.119 / 0.115 m
    without_robot_error = error_statistics(run_experiment(
        runs=10, seed=3, noise=PozyxNoise(robot_offset_sigma=0.0, robot_jitter_sigma=0.0)))
    assert without_robot_error["overall"]["distance"]["mean"] < 0.6 * overall["distance"]["mean"]


def test_uwb_reproduce_json_has_per_anchor_statistics_and_is_seeded():
    proc = run_script("uwb_equipment", "uwb_reproduce", "--runs", "3", "--json")
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)
    assert set(result["anchors"]) == set(PAPER_ANCHORS)
    for stats in result["anchors"].values():
        assert stats["detections"] == 3
        for axis in ("x", "y", "distance"):
            assert 0.0 <= stats[axis]["min"] <= stats[axis]["mean"] <= stats[axis]["max"] < 1.0
    assert result["overall"]["detections"] == 12
    assert result["paper"]["x"]["mean"] == 0.119 and "Gaussian sigma 0.1 m" in result["noise_model"]
    again = run_script("uwb_equipment", "uwb_reproduce", "--runs", "3", "--json")
    other = run_script("uwb_equipment", "uwb_reproduce", "--runs", "3", "--json", "--seed", "1")
    assert again.stdout == proc.stdout and other.stdout != proc.stdout


def test_uwb_reproduce_table_shows_each_anchor_beside_the_paper():
    proc = run_script("uwb_equipment", "uwb_reproduce", "--runs", "2", "--noise", "range_sigma=0.05")
    assert proc.returncode == 0, proc.stderr
    rows = {line.split()[0]: line for line in proc.stdout.splitlines() if line.strip()}
    assert {"id34", "id36", "id38", "id40", "all", "paper"} <= set(rows)
    assert "0.119" in rows["paper"] and "0.638" in rows["paper"]
    assert "Gaussian sigma 0.05 m" in proc.stdout


@pytest.mark.parametrize("args, message", [
    (["--runs", "0"], "--runs must be at least 1, got 0"),
    (["--runs", "many"], "argument --runs: invalid int value: 'many'"),
    (["--loss", "l2"], "argument --loss: invalid choice: 'l2'"),
    (["--positions", "3"], "--positions must be at least 4, got 3"),
    (["--noise", "gremlins=1"], "--noise expects NAME=VALUE with NAME one of"),
    (["--noise", "nlos_fraction=2"], "--noise nlos_fraction: a fraction must be at most 1"),
    (["--bogus"], "unrecognized arguments: --bogus"),
])
def test_uwb_reproduce_bad_arguments_exit_2_with_one_line(args, message):
    proc = run_script("uwb_equipment", "uwb_reproduce", *args)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("uwb_reproduce: error: ") and message in lines[0], proc.stderr
