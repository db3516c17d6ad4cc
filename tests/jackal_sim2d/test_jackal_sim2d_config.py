"""jackal_sim2d config: ROS parameters -> frozen dataclasses, YAML lists with clear errors."""
import math

import numpy as np
import pytest

from jackal_sim2d import config
from jackal_sim2d.simulation import Simulation

PKG_CONFIG = config.__file__.rsplit("/src/", 1)[0] + "/config"


def test_defaults_are_a_jackal_with_the_papers_sensors():
    c = config.SimConfig()
    assert (c.robot.length, c.robot.width, c.robot.max_linear_velocity, c.robot.max_angular_velocity) == \
        (0.51, 0.43, 2.0, 4.0)
    assert (c.lidar.beam_count, c.lidar.height, c.lidar.range_max, c.uwb.tag_height) == (720, 0.3, 30.0, 0.78)
    assert (c.spawn_x, c.spawn_y, c.physics_step) == (2.0, 15.0, 0.01)


def test_from_params_sets_fields_by_their_ros_names_and_reports_unknown_ones():
    c, unused = config.from_params({"lidar_height": 0.5, "uwb_rate": "5", "x": 10, "seed": 3,
                                    "closed_doors": "D01, D05", "lidar_range_sigmaa": 0.1, "building": "b.ifc"})
    assert (c.lidar.height, c.uwb.rate, c.spawn_x, c.seed, c.closed_doors) == (0.5, 5.0, 10.0, 3, ("D01", "D05"))
    assert unused == ["building", "lidar_range_sigmaa"]


@pytest.mark.parametrize("params, message", [
    ({"lidar_height": "high"}, "parameter lidar_height: expected a number, got 'high'"),
    ({"range_min": 40.0}, "parameter range_min: must be below range_max"),
    ({"uwb_nlos_probability": 1.5}, "parameter uwb_nlos_probability: must be in"),
    ({"physics_step": 0}, "parameter physics_step: must be > 0"),
    ({"seed": 1.5}, "parameter seed: expected an integer"),
    ({"robot_length": True}, "parameter robot_length: expected a number"),
    ({"odom_noise_rot_from_rot": -1.0}, "parameter odom_noise_rot_from_rot: must be >= 0"),
    ({"closed_doors": 3}, "parameter closed_doors: expected a list"),
])
def test_bad_parameters_name_themselves(params, message):
    with pytest.raises(config.ConfigError, match=message.replace("(", r"\(")):
        config.from_params(params)


def test_every_parameter_is_documented_and_unique():
    rows = config.parameters()
    names = [name for name, _, _ in rows]
    assert len(names) == len(set(names))
    assert all(doc for _, _, doc in rows)
    assert {"lidar_height", "uwb_tag_height", "uwb_max_range", "uwb_nlos_probability", "scan_rate",
            "closed_doors", "odom_rate", "uwb_rate"} <= set(names)


def test_rates_are_whole_numbers_of_steps(sample_building):
    cfg, _ = config.from_params({"odom_rate": 50, "scan_rate": 10, "uwb_rate": 4})
    counts = {"odometry": 0, "scan": 0, "uwb": 0}
    with Simulation(sample_building, cfg, [config.Anchor("a", "a", 2.0, 20.0, 1.0)]) as sim:
        for _ in range(100):
            out = sim.step()
            counts = {k: counts[k] + (getattr(out, k) is not None) for k in counts}
        assert sim.time == pytest.approx(1.0)
    assert counts == {"odometry": 50, "scan": 10, "uwb": 4}


def test_same_seed_same_run(sample_building):
    def run(seed):
        cfg, _ = config.from_params({"seed": seed, "cmd_vel_timeout": 0.0})
        with Simulation(sample_building, cfg, [config.Anchor("a", "a", 2.0, 20.0, 1.0)]) as sim:
            out = sim.drive(0.5, 0.3, 1.0)
            return sim.odom_pose, out[-1].scan, [m.range for m in out[-1].uwb]
    a, b, c = run(1), run(1), run(2)
    assert a[0] == b[0] and np.array_equal(a[1], b[1]) and a[2] == b[2]
    assert a[0] != c[0] and not np.array_equal(a[1], c[1]) and a[2] != c[2]


def test_sample_yaml_files_load():
    anchors = config.load_anchors(f"{PKG_CONFIG}/anchors_sample.yaml")
    assert [a.id for a in anchors] == ["A1", "A2"]
    (pallet,) = config.load_obstacles(f"{PKG_CONFIG}/obstacles_sample.yaml")
    assert (pallet.x, pallet.y, pallet.size_x, pallet.size_y, pallet.material) == (43.0, 6.3, 1.2, 0.6, "other")


def test_the_sample_pallet_leaves_room_to_pass(sample_building):
    obstacles = config.load_obstacles(f"{PKG_CONFIG}/obstacles_sample.yaml")
    cfg, _ = config.from_params({"x": 40.0, "y": 5.0, "cmd_vel_timeout": 0.0})
    with Simulation(sample_building, cfg, (), obstacles) as sim:
        sim.drive(1.0, 0.0, 6.0)
        assert sim.true_pose[0] == pytest.approx(46.0, abs=0.05)


def write(tmp_path, text):
    path = tmp_path / "list.yaml"
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize("text, message", [
    ("- {id: A1, x: 1, y: 2}\n", r"list.yaml: anchor 1 \(A1\): missing z"),
    ("- {id: A1, x: 1, y: 2, z: 1}\n- {id: A1, x: 3, y: 2, z: 1}\n", r"anchor 2 \(A1\): duplicate anchor id"),
    ("- {id: A1, x: one, y: 2, z: 1}\n", r"anchor 1 \(A1\): x must be a number, got 'one'"),
    ("- {id: A1, x: 1, y: 2, z: 1, colour: red}\n", r"anchor 1 \(A1\): unknown key\(s\) colour"),
    ("anchors: [1, 2]\n", r"anchor 1: expected a mapping"),
    ("beacons: []\n", r"expected a list, or a mapping with the single key 'anchors'"),
    ("- {id: A1\n", r"list.yaml: not valid YAML \(line"),
])
def test_bad_anchor_files_name_the_file_and_entry(tmp_path, text, message):
    with pytest.raises(config.ConfigError, match=message):
        config.load_anchors(write(tmp_path, text))


@pytest.mark.parametrize("text, message", [
    ("- {name: p, x: 1, y: 2, size_x: 1}\n", r"obstacle 1 \(p\): missing size_y"),
    ("- {name: p, x: 1, y: 2, size_x: 1, size_y: -1}\n", r"obstacle 1 \(p\): size_y must be a finite number > 0"),
    ("- {name: p, x: 1, y: 2, size_x: 1, size_y: 1, material: wood}\n", r"material must be one of concrete"),
])
def test_bad_obstacle_files_name_the_file_and_entry(tmp_path, text, message):
    with pytest.raises(config.ConfigError, match=message):
        config.load_obstacles(write(tmp_path, text))


def test_missing_and_empty_files(tmp_path):
    with pytest.raises(config.ConfigError, match=r"nothere.yaml: cannot read anchors file"):
        config.load_anchors(str(tmp_path / "nothere.yaml"))
    assert config.load_obstacles(write(tmp_path, "")) == []
    assert config.load_obstacles(write(tmp_path, "obstacles:\n")) == []
    (box,) = config.load_obstacles(write(tmp_path, "- {name: b, x: 1, y: 2, size_x: 1, size_y: 1}\n"))
    assert (box.yaw, box.height, box.material) == (0.0, 1.0, "other")
    assert math.isfinite(box.x)
