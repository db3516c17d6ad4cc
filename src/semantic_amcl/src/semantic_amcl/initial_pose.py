"""Where the filter starts (no ROS in here; the node reads the parameters and messages).

* the ``~initial_pose_*`` / ``~initial_cov_*`` parameters, as ROS amcl has them;
* after a respawn, the robot's pose now: the map -> odom the node saved before it died
  (``~saved_map_to_odom``) composed with the odometry since, with a floor on the spread;
* an ``initialpose`` message, checked (frame, NaN, zero quaternion) before it is used;
* what the node saves for its next start (:func:`saved_pose_params`).
"""
import math

import numpy as np

from .transforms import compose

#: Spread of the cloud after a restart: odometry drift over the few seconds the node was down.
RESTART_MIN_STD_XY, RESTART_MIN_STD_YAW = 0.1, 0.05


class InitialPoseError(ValueError):
    """An initial pose message the node ignores; the message says why (the node logs it)."""


def finite(*values):
    return all(isinstance(v, (int, float)) and math.isfinite(v) for v in values)


def fleet_initial_pose(fleet_file, robot, spawn):
    """{initial_pose_x/y/a: value} of ``robot``'s spawn pose in ``fleet_file`` (``spawn(file,
    robot)`` -> (x, y, yaw): birs_planner.planning.fleet.fleet_spawn); ValueError without a robot."""
    if not robot:
        raise ValueError("~fleet is set but the node is in no robot's namespace: set ~robot_name")
    return dict(zip(("initial_pose_x", "initial_pose_y", "initial_pose_a"), spawn(fleet_file, robot)))


def initial_pose_from_params(get):
    """(mean (x, y, yaw), 3 x 3 covariance) from the initial pose parameters; ``get(name,
    default)`` reads the private parameter ``name``. Defaults: ROS amcl's."""
    g = lambda name, default: float(get(name, default))  # noqa: E731
    mean = (g("initial_pose_x", 0.0), g("initial_pose_y", 0.0), g("initial_pose_a", 0.0))
    cov = np.diag([g("initial_cov_xx", 0.5 ** 2), g("initial_cov_yy", 0.5 ** 2), g("initial_cov_aa", (math.pi / 12) ** 2)])
    return mean, cov


def saved_map_to_odom(saved):
    """``~saved_map_to_odom`` as [x, y, yaw] when it is one (a respawn), else None (a first start)."""
    if not (isinstance(saved, list) and len(saved) == 3 and finite(*saved)):
        return None
    return saved


def pose_after_restart(saved, odom):
    """The robot's pose now: the saved map -> odom followed by the odometry ``odom`` (x, y, yaw),
    which kept running while the node was down."""
    return compose(saved, odom)


def restart_covariance(cov):
    """``cov`` with at least the spread odometry drift gives over a restart."""
    return np.maximum(cov, np.diag([RESTART_MIN_STD_XY ** 2, RESTART_MIN_STD_XY ** 2, RESTART_MIN_STD_YAW ** 2]))


def check_initial_pose(frame, global_frame, x, y, quaternion, covariance):
    """Raise :class:`InitialPoseError` when an initial pose message is not usable: in another
    frame than ``global_frame`` (an empty frame is taken as it), with NaN or infinite values, or
    with a zero quaternion (x, y, z, w). ``covariance``: the message's 36 values."""
    frame = frame.lstrip("/")
    if frame and frame != global_frame:
        raise InitialPoseError(f"ignoring initial pose in frame {frame!r}: initial poses must be in {global_frame!r}")
    c = list(covariance)
    if not finite(x, y, *quaternion, *c):
        raise InitialPoseError(f"ignoring initial pose with NaN or infinite values: ({x}, {y}), "
                               f"covariance {[c[0], c[7], c[35]]}")
    if all(v == 0.0 for v in quaternion):
        raise InitialPoseError("ignoring initial pose with a zero quaternion")


def covariance_3x3(c):
    """x, y, yaw covariance of a ROS pose covariance (36 values, row-major x y z roll pitch yaw)."""
    return np.array([[c[0], c[1], c[5]], [c[6], c[7], c[11]], [c[30], c[31], c[35]]])


def covariance_6x6(cov):
    """ROS pose covariance (36 values) of an x, y, yaw covariance, zero elsewhere."""
    out = [0.0] * 36
    for i, k in enumerate((0, 1, 5)):
        for j, m in enumerate((0, 1, 5)):
            out[6 * k + m] = float(cov[i, j])
    return out


def saved_pose_params(estimate, map_to_odom):
    """[(parameter name, value)] the node writes back (like amcl) so that a respawn starts where
    the robot is: the estimate as ``initial_pose_*`` / ``initial_cov_*`` and, once there is one,
    the map -> odom as ``saved_map_to_odom``."""
    params = [(name, float(v)) for name, v in (
        ("initial_pose_x", estimate.mean[0]), ("initial_pose_y", estimate.mean[1]), ("initial_pose_a", estimate.mean[2]),
        ("initial_cov_xx", estimate.cov[0, 0]), ("initial_cov_yy", estimate.cov[1, 1]), ("initial_cov_aa", estimate.cov[2, 2]))]
    if map_to_odom is not None:
        params.append(("saved_map_to_odom", [float(v) for v in map_to_odom]))
    return params
