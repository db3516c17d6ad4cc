"""What the amcl node decides, without ROS: the initial pose (parameters, a respawn, an
initialpose message), the scan it turns a LaserScan into, the tf stamps it publishes, and the
filter step it runs per scan (semantic_amcl.initial_pose, scan_input, tf_stamps, localizer)."""
import math
from types import SimpleNamespace

import numpy as np
import pytest

from semantic_amcl import initial_pose as ip
from semantic_amcl.amcl import Amcl, AmclError, AmclParams
from semantic_amcl.budget import BudgetParams, UpdateBudget
from semantic_amcl.localizer import Localizer
from semantic_amcl.scan_input import estimate_spread, scan_in_base
from semantic_amcl.sensors import ScanError
from semantic_amcl.tf_stamps import FRESH_STEP_NS, TfStamps
from semantic_amcl.transforms import compose, map_to_odom
from semantic_amcl_helpers import synthetic_building


# -- initial pose ------------------------------------------------------------------------------
def test_initial_pose_parameters_default_to_ros_amcl():
    mean, cov = ip.initial_pose_from_params(lambda name, default: default)
    assert mean == (0.0, 0.0, 0.0)
    assert np.allclose(np.diag(cov), [0.25, 0.25, (math.pi / 12) ** 2]) and np.count_nonzero(cov - np.diag(np.diag(cov))) == 0


def test_initial_pose_parameters_are_read_as_numbers():
    given = {"initial_pose_x": 3, "initial_pose_y": "1.5", "initial_pose_a": 0.5, "initial_cov_xx": 0.01}
    mean, cov = ip.initial_pose_from_params(lambda name, default: given.get(name, default))
    assert mean == (3.0, 1.5, 0.5) and all(isinstance(v, float) for v in mean)
    assert cov[0, 0] == 0.01 and cov[1, 1] == 0.25


@pytest.mark.parametrize("saved", [None, [1.0, 2.0], [1.0, 2.0, float("nan")], "1 2 3", [1.0, "2", 3.0]])
def test_no_saved_map_to_odom_is_a_first_start(saved):
    assert ip.saved_map_to_odom(saved) is None


def test_after_a_restart_the_pose_is_the_saved_map_to_odom_and_the_odometry_since():
    saved = ip.saved_map_to_odom([2.0, 1.0, math.pi / 2])
    assert saved == [2.0, 1.0, math.pi / 2]
    x, y, yaw = ip.pose_after_restart(saved, (1.0, 0.0, 0.1))  # 1 m ahead in odom = 1 m along +y in map
    assert (x, y, yaw) == pytest.approx((2.0, 2.0, math.pi / 2 + 0.1))
    assert ip.pose_after_restart(saved, (0.5, -0.2, 0.3)) == compose(saved, (0.5, -0.2, 0.3))


def test_restart_covariance_has_a_floor_and_keeps_a_wider_spread():
    floor = np.diag([ip.RESTART_MIN_STD_XY ** 2, ip.RESTART_MIN_STD_XY ** 2, ip.RESTART_MIN_STD_YAW ** 2])
    assert np.array_equal(ip.restart_covariance(np.zeros((3, 3))), floor)
    wide = np.diag([1.0, 2.0, 0.5])
    assert np.array_equal(ip.restart_covariance(wide), wide)


COV = [0.0] * 36


@pytest.mark.parametrize("frame", ["", "map", "/map"])
def test_an_initial_pose_in_the_global_frame_is_accepted(frame):
    ip.check_initial_pose(frame, "map", 1.0, 2.0, (0.0, 0.0, 0.0, 1.0), COV)


@pytest.mark.parametrize("frame, x, q, cov, message", [
    ("odom", 1.0, (0, 0, 0, 1.0), COV, "ignoring initial pose in frame 'odom': initial poses must be in 'map'"),
    ("/odom", 1.0, (0, 0, 0, 1.0), COV, "ignoring initial pose in frame 'odom': initial poses must be in 'map'"),
    ("map", float("nan"), (0, 0, 0, 1.0), COV,
     "ignoring initial pose with NaN or infinite values: (nan, 2.0), covariance [0.0, 0.0, 0.0]"),
    ("map", 1.0, (0, 0, 0, 1.0), [float("inf")] + COV[1:],
     "ignoring initial pose with NaN or infinite values: (1.0, 2.0), covariance [inf, 0.0, 0.0]"),
    ("map", 1.0, (0, 0, float("nan"), 1.0), COV,
     "ignoring initial pose with NaN or infinite values: (1.0, 2.0), covariance [0.0, 0.0, 0.0]"),
    ("map", 1.0, (0.0, 0.0, 0.0, 0.0), COV, "ignoring initial pose with a zero quaternion"),
])
def test_an_unusable_initial_pose_is_refused_with_the_reason(frame, x, q, cov, message):
    with pytest.raises(ip.InitialPoseError) as err:
        ip.check_initial_pose(frame, "map", x, 2.0, q, cov)
    assert str(err.value) == message


def test_pose_covariance_round_trips_between_3x3_and_ros_6x6():
    cov = np.array([[0.1, 0.01, 0.02], [0.01, 0.2, 0.03], [0.02, 0.03, 0.3]])
    ros = ip.covariance_6x6(cov)
    assert len(ros) == 36 and ros[0] == 0.1 and ros[7] == 0.2 and ros[35] == 0.3 and ros[5] == 0.02 and ros[31] == 0.03
    assert sum(1 for v in ros if v) == 9
    assert np.array_equal(ip.covariance_3x3(ros), cov)


def test_saved_pose_params_are_the_estimate_and_the_map_to_odom():
    est = SimpleNamespace(mean=np.array([1.0, 2.0, 0.5]), cov=np.diag([0.1, 0.2, 0.3]))
    params = dict(ip.saved_pose_params(est, None))
    assert params == {"initial_pose_x": 1.0, "initial_pose_y": 2.0, "initial_pose_a": 0.5,
                      "initial_cov_xx": 0.1, "initial_cov_yy": 0.2, "initial_cov_aa": 0.3}
    assert all(type(v) is float for v in params.values())
    with_mto = dict(ip.saved_pose_params(est, (0.5, np.float64(0.25), 0.1)))
    assert with_mto["saved_map_to_odom"] == [0.5, 0.25, 0.1] and type(with_mto["saved_map_to_odom"][1]) is float


# -- scans -------------------------------------------------------------------------------------
PARAMS = AmclParams()
UPRIGHT = (0.0, 0.0, 0.0, 1.0)


def test_a_laser_scan_becomes_a_scan_in_the_base_frame():
    ranges = [1.0, 2.0, float("nan"), 3.0]
    scan = scan_in_base(ranges, -0.5, 0.25, 0.1, 10.0, (0.2, -0.1), UPRIGHT, PARAMS)
    assert scan.ranges.tolist() == [1.0, 2.0, 3.0]  # NaN dropped
    assert scan.angles == pytest.approx([-0.5, -0.25, 0.25])
    # upside down (rolled by pi): the beams turn the other way
    flipped = scan_in_base(ranges, -0.5, 0.25, 0.1, 10.0, (0.2, -0.1), (1.0, 0.0, 0.0, 0.0), PARAMS)
    assert flipped.angles == pytest.approx([0.5, 0.25, -0.25])


@pytest.mark.parametrize("ranges, angle_min, increment, message", [
    ([], -0.5, 0.25, "0 ranges, angle_min -0.5, increment 0.25"),
    ([1.0], float("nan"), 0.25, "1 ranges, angle_min nan, increment 0.25"),
    ([1.0, 2.0], 0.0, float("inf"), "2 ranges, angle_min 0.0, increment inf"),
])
def test_a_scan_without_beams_or_angles_is_refused(ranges, angle_min, increment, message):
    with pytest.raises(ScanError, match=f"^{message}$"):
        scan_in_base(ranges, angle_min, increment, 0.1, 10.0, (0.0, 0.0), UPRIGHT, PARAMS)


def test_a_scan_without_a_usable_beam_is_refused():
    with pytest.raises(ScanError, match="no valid beam"):
        scan_in_base([float("nan")] * 3, 0.0, 0.1, 0.1, 10.0, (0.0, 0.0), UPRIGHT, PARAMS)


def test_estimate_spread_is_the_widest_horizontal_and_the_heading_std():
    est = SimpleNamespace(cov=np.array([[0.04, 0.0, 0.0], [0.0, 0.09, 0.0], [0.0, 0.0, 0.01]]))
    assert estimate_spread(est) == pytest.approx((0.3, 0.1))
    est = SimpleNamespace(cov=np.array([[-1e-12, 0.0, 0.0], [0.0, -1e-12, 0.0], [0.0, 0.0, -1e-12]]))
    assert estimate_spread(est) == (0.0, 0.0)  # rounding below zero is no spread


# -- tf stamps ---------------------------------------------------------------------------------
def test_tf_stamps_never_repeat_or_go_back_except_for_a_clock_reset():
    stamps = TfStamps()
    assert stamps.next(10_000_000_000) == 10_000_000_000
    assert stamps.next(10_000_000_000) is None  # a repeat from the timer: skipped
    assert stamps.next(9_000_000_000) is None  # behind: skipped
    assert stamps.next(10_000_000_000, fresh=True) == 10_000_000_000 + FRESH_STEP_NS  # a new correction: just after
    assert stamps.next(9_000_000_000, fresh=True) == 10_000_000_000 + 2 * FRESH_STEP_NS
    assert stamps.next(11_000_000_000) == 11_000_000_000
    assert stamps.next(1_000_000_000) == 1_000_000_000  # more than 5 s back: the clock was reset
    assert stamps.last_ns == 1_000_000_000


# -- the filter step ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def building():
    return synthetic_building()


def localizer_on(building, update_time_budget=0.1):
    params = AmclParams(max_particles=500, laser_max_beams=30)
    amcl = Amcl(params, building, seed=3)
    budget = UpdateBudget(BudgetParams(update_time_budget=update_time_budget), params.laser_max_beams,
                          params.max_particles, params.min_particles)
    return Localizer(amcl, budget)


def test_an_update_gives_the_map_to_odom_of_its_estimate(building):
    from semantic_amcl.map import ReferenceCaster, SensorMap
    from semantic_amcl.sensors import Scan
    from semantic_amcl_helpers import simulate_scan
    loc = localizer_on(building)
    with pytest.raises(AmclError):
        loc.update((0.0, 0.0, 0.0), None)  # not initialised
    loc.initialize((12.0, 11.5, 0.0), np.diag([0.01, 0.01, 0.001]))
    assert loc.map_to_odom is None  # no odometry yet
    angles = np.linspace(-math.pi, math.pi, 90, endpoint=False)
    caster = ReferenceCaster(SensorMap.from_grid(building, ("glass",)))
    scan = Scan.from_ranges(simulate_scan(caster, (12.0, 11.5, 0.0), angles, 20.0, np.random.default_rng(0)),
                            angles, 0.05, 20.0)
    odom = (1.0, 0.5, 0.2)
    loc.amcl.request_nomotion_update()
    result, converged = loc.update(odom, scan)
    assert result.updated and not converged and loc.last_odom == odom
    assert loc.map_to_odom == map_to_odom(result.estimate.mean, odom)
    # a new initial pose shows at once, through the last odometry
    loc.initialize((14.0, 11.5, 0.5), np.diag([0.01, 0.01, 0.001]))
    assert loc.map_to_odom == map_to_odom(loc.amcl.estimate.mean, odom)


def test_a_late_update_is_described_with_the_lowered_limits(building):
    loc = localizer_on(building, update_time_budget=0.05)
    assert loc.budget.observe(0.2, 0.0)
    beams, cap = loc.budget.limits()
    assert loc.late_message(0.2, 0.01) == (
        f"late: an update took 0.200 s and its scan had waited 0.010 s (budget 0.05 s): now {beams} beams, "
        f"at most {cap} particles (1 late updates so far)")


def test_the_first_map_starts_the_filter_from_the_initial_pose_or_the_restart(building):
    params = AmclParams(max_particles=300, laser_max_beams=30)
    loc = Localizer(Amcl(params, seed=1), UpdateBudget(BudgetParams(), 30, 300, params.min_particles))
    cov = np.diag([0.25, 0.25, 0.07])
    asked = []
    message, failed = loc.use_map_models(loc.amcl.build_map_models(building),
                                         lambda: asked.append(1) or ((12.0, 11.5, 0.0), cov, None))
    assert not failed and message == "300 particles around (12.00, 11.50, 0.00)" and asked == [1]
    assert np.allclose(loc.amcl.estimate.mean[:2], (12.0, 11.5), atol=0.2)
    # a later map keeps the particles: the initial pose is not asked again
    assert loc.use_map_models(loc.amcl.build_map_models(building), lambda: asked.append(2)) == ("", False)
    assert asked == [1]
    # after a restart the pose now wins over the parameters, with at least the restart spread
    loc = Localizer(Amcl(params, seed=1), UpdateBudget(BudgetParams(), 30, 300, params.min_particles))
    message, _ = loc.use_map_models(loc.amcl.build_map_models(building),
                                    lambda: ((12.0, 11.5, 0.0), np.diag([1e-6] * 3), (14.0, 11.5, 0.3)))
    assert message.endswith("around (14.00, 11.50, 0.30)")
    assert np.std(loc.amcl.particles[:, 0]) >= 0.5 * ip.RESTART_MIN_STD_XY
    # unusable parameters: an error to log, and the cloud spread over the map instead
    loc = Localizer(Amcl(params, seed=1), UpdateBudget(BudgetParams(), 30, 300, params.min_particles))
    message, failed = loc.use_map_models(loc.amcl.build_map_models(building),
                                         lambda: ((float("nan"), 0.0, 0.0), cov, None))
    assert failed and message.startswith("bad initial pose parameters") and loc.amcl.initialized


def test_a_fleet_file_gives_the_robots_spawn_pose_and_needs_a_robot():
    spawns = {"jackal2": (3.0, 4.0, 1.5)}
    assert ip.fleet_initial_pose("fleet.yaml", "jackal2", lambda f, r: spawns[r]) == {
        "initial_pose_x": 3.0, "initial_pose_y": 4.0, "initial_pose_a": 1.5}
    with pytest.raises(ValueError, match="no robot's namespace"):
        ip.fleet_initial_pose("fleet.yaml", "", lambda f, r: spawns[r])


def test_transparent_classes_may_be_given_as_one_string():
    assert AmclParams.from_dict({"laser_transparent_classes": "glass,door"}).laser_transparent_classes == ("glass", "door")
    assert AmclParams.from_dict({"laser_transparent_classes": "[glass door]"}).laser_transparent_classes == ("glass", "door")
    assert AmclParams.from_dict({"laser_transparent_classes": ["glass"]}).laser_transparent_classes == ("glass",)


def test_a_storey_pose_waits_for_its_storey_map_then_starts_the_filter_there(building):
    """Issue 37: the storey switch's pose may come before the new storey's map is in use."""
    params = AmclParams(max_particles=300, laser_max_beams=30)
    loc = Localizer(Amcl(params, seed=1), UpdateBudget(BudgetParams(), 30, 300, params.min_particles))
    cov = np.diag([0.09, 0.09, 0.07])
    loc.use_map_models(loc.amcl.build_map_models(building), lambda: ((12.0, 11.5, 0.0), cov, None), "L0")
    assert loc.map_storey == "L0"
    message, failed = loc.storey_pose("L1", (14.0, 11.5, 0.5), cov)  # L0's map still in use
    assert not failed and message.startswith("waiting for storey L1's map")
    assert np.allclose(loc.amcl.estimate.mean[:2], (12.0, 11.5), atol=0.3)  # not moved on L0's map
    message, failed = loc.use_map_models(loc.amcl.build_map_models(building), lambda: None, "L1")
    assert not failed and message == "storey L1: 300 particles around (14.00, 11.50, 0.50)"
    assert np.allclose(loc.amcl.estimate.mean[:2], (14.0, 11.5), atol=0.3) and loc.pending_pose is None
    # on the storey in use (a person carried it on the same storey): at once
    message, _ = loc.storey_pose("L1", (12.0, 11.5, 0.0), cov)
    assert message.startswith("storey L1: 300 particles") and np.allclose(loc.amcl.estimate.mean[:2], (12, 11.5), atol=0.3)
    assert loc.storey_pose("L1", (float("nan"), 0.0, 0.0), cov)[1]  # unusable: an error, the filter kept
