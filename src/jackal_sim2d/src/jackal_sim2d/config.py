"""Parameters of the simulator and the YAML files of UWB anchors and extra obstacles.

Every field of the frozen parameter dataclasses is one ROS parameter of the ``simulator``
node; its name is ``metadata["param"]`` and its meaning ``metadata["doc"]`` (print them all
with ``python3 -m jackal_sim2d.config``). :func:`from_params` turns the node's private
parameter dictionary into a :class:`SimConfig`, so defaults live here and nowhere else.

Bad values raise :class:`ConfigError` (a ValueError) naming the parameter, or the file and
entry of a YAML list.
"""
from dataclasses import dataclass, field, fields
import math
from typing import Tuple

from birs_planner.planning.fleet import FleetFileError, load_fleet
from birs_planner.common.params import read_yaml_list

#: Material classes an extra obstacle may have (birs_planner.bim.MATERIAL_CLASSES less "free").
OBSTACLE_MATERIALS = ("concrete", "drywall", "glass", "door", "furniture", "other")


class ConfigError(ValueError):
    """A bad parameter or YAML entry; the message names it."""


def _param(default, name, doc):
    return field(default=default, metadata={"param": name, "doc": doc})


def _require(ok, name, text):
    if not ok:
        raise ConfigError(f"parameter {name}: {text}")


def _check_positive(obj, *attrs):
    for attr in attrs:
        value = getattr(obj, attr)
        _require(math.isfinite(value) and value > 0, param_name(type(obj), attr), f"must be > 0, got {value!r}")


def _check_non_negative(obj, *attrs):
    for attr in attrs:
        value = getattr(obj, attr)
        _require(math.isfinite(value) and value >= 0, param_name(type(obj), attr), f"must be >= 0, got {value!r}")


@dataclass(frozen=True)
class RobotConfig:
    """A Clearpath Jackal: footprint, limits of its velocity controller.

    Velocity and acceleration limits are those of ``jackal_control/config/control.yaml``.
    """

    length: float = _param(0.51, "robot_length", "m, footprint along base_link x")
    width: float = _param(0.43, "robot_width", "m, footprint along base_link y")
    height: float = _param(0.25, "robot_height", "m, top of the collision box above the floor")
    ground_clearance: float = _param(
        0.03, "robot_ground_clearance",
        "m, bottom of the collision box above the floor (keeps floor slabs out of contact)")
    max_linear_velocity: float = _param(2.0, "max_linear_velocity", "m/s, |cmd_vel.linear.x| is clamped to it")
    max_angular_velocity: float = _param(4.0, "max_angular_velocity", "rad/s, |cmd_vel.angular.z| is clamped to it")
    max_linear_acceleration: float = _param(20.0, "max_linear_acceleration", "m/s^2")
    max_angular_acceleration: float = _param(25.0, "max_angular_acceleration", "rad/s^2")
    cmd_vel_timeout: float = _param(
        0.5, "cmd_vel_timeout",
        "s of sim time without a command after which the robot brakes to a stop; <= 0 never")

    def __post_init__(self):
        _check_positive(self, "length", "width", "height", "max_linear_velocity", "max_angular_velocity",
                        "max_linear_acceleration", "max_angular_acceleration")
        _check_non_negative(self, "ground_clearance")
        _require(self.ground_clearance < self.height, param_name(RobotConfig, "ground_clearance"),
                 f"must be below robot_height ({self.height}), got {self.ground_clearance}")


@dataclass(frozen=True)
class OdometryNoise:
    """Wheel-odometry error: systematic scale errors plus a random walk in the increments.

    Each physics step the true increment (translation ``dt`` m, rotation ``dr`` rad) is read as::

        dt' = dt * (1 + trans_scale_error) + N(0, trans_from_trans*|dt| + trans_from_rot*|dr|)
        dr' = dr * (1 + rot_scale_error)   + N(0, rot_from_rot*|dr|   + rot_from_trans*|dt|)

    The random terms play the roles of amcl's ``odom_alpha3, alpha4, alpha1, alpha2``
    (Probabilistic Robotics, table 5.6) but, unlike amcl's, their *variance* grows linearly with
    the motion, so the drift does not depend on the physics step: after D metres straight the
    along-track error has standard deviation sqrt(trans_from_trans * D), and the systematic
    part adds trans_scale_error * D. A robot standing still has no drift. All zero: exact odometry.
    """

    trans_from_trans: float = _param(
        0.0004, "odom_noise_trans_from_trans", "m^2 per m travelled: translation variance (amcl alpha3's role)")
    trans_from_rot: float = _param(
        0.0, "odom_noise_trans_from_rot", "m^2 per rad turned: translation variance (amcl alpha4's role)")
    rot_from_rot: float = _param(
        0.0025, "odom_noise_rot_from_rot", "rad^2 per rad turned: rotation variance (amcl alpha1's role)")
    rot_from_trans: float = _param(
        0.0001, "odom_noise_rot_from_trans", "rad^2 per m travelled: rotation variance (amcl alpha2's role)")
    trans_scale_error: float = _param(
        0.0, "odom_trans_scale_error", "relative, e.g. 0.01: odometry over-reads distances by 1 % (wheel radius)")
    rot_scale_error: float = _param(
        0.0, "odom_rot_scale_error", "relative, e.g. 0.02: odometry over-reads rotations by 2 % (track width)")

    def __post_init__(self):
        _check_non_negative(self, "trans_from_trans", "trans_from_rot", "rot_from_rot", "rot_from_trans")
        for attr in ("trans_scale_error", "rot_scale_error"):
            value = getattr(self, attr)
            _require(math.isfinite(value) and value > -1.0, param_name(OdometryNoise, attr),
                     f"must be a finite number > -1, got {value!r}")

    @property
    def is_exact(self):
        return all(getattr(self, f.name) == 0.0 for f in fields(self))


@dataclass(frozen=True)
class LidarConfig:
    """A 2-D planar scanner (a Hokuyo UST-20LX / one VLP-16 ring) at a fixed height.

    Beams start at the laser origin and see every building element except glass. Ranges follow
    REP 117: no return within range_max -> +inf, a hit closer than range_min -> -inf. A full
    circle (angle_max - angle_min = 2 pi) has round(2 pi / angle_increment) beams, the last one
    at angle_max - angle_increment; otherwise the beams go from angle_min to angle_max inclusive.
    All beams of a scan are taken at the same instant (time_increment 0).
    """

    height: float = _param(0.3, "lidar_height", "m, scan plane above the floor (= laser frame z in base_link)")
    offset_x: float = _param(0.12, "laser_offset_x", "m, laser frame x in base_link")
    offset_y: float = _param(0.0, "laser_offset_y", "m, laser frame y in base_link")
    angle_min: float = _param(-math.pi, "angle_min", "rad, first beam, counter-clockwise from laser x")
    angle_max: float = _param(math.pi, "angle_max", "rad, end of the scan (see the class docstring)")
    angle_increment: float = _param(math.radians(0.5), "angle_increment", "rad between beams (0.5 deg: 720 beams)")
    range_min: float = _param(0.1, "range_min", "m")
    range_max: float = _param(30.0, "range_max", "m")
    range_sigma: float = _param(0.01, "lidar_range_sigma", "m, standard deviation of the Gaussian range noise")
    rate: float = _param(10.0, "scan_rate", "Hz (rounded to a whole number of physics steps)")
    threads: int = _param(1, "lidar_threads", "threads of pybullet's rayTestBatch (0: all cores)")

    def __post_init__(self):
        _check_positive(self, "height", "angle_increment", "range_max", "rate")
        _check_non_negative(self, "range_min", "range_sigma")
        _require(self.angle_max > self.angle_min, "angle_max", f"must exceed angle_min ({self.angle_min})")
        _require(self.angle_max - self.angle_min <= 2 * math.pi + 1e-9, "angle_max",
                 "angle_max - angle_min must not exceed 2 pi")
        _require(self.range_min < self.range_max, "range_min", f"must be below range_max ({self.range_max})")
        _require(self.threads >= 0, "lidar_threads", f"must be >= 0, got {self.threads}")

    @property
    def is_full_circle(self):
        return self.angle_max - self.angle_min >= 2 * math.pi - 1e-6

    @property
    def beam_count(self):
        span = self.angle_max - self.angle_min
        if self.is_full_circle:
            return int(round(2 * math.pi / self.angle_increment))
        return int(math.floor(span / self.angle_increment + 1e-9)) + 1

    @property
    def last_angle(self):
        """The angle of the last beam (LaserScan.angle_max)."""
        return self.angle_min + (self.beam_count - 1) * self.angle_increment


@dataclass(frozen=True)
class UwbConfig:
    """The robot's UWB tag ranging to anchors, like a Pozyx module (see :mod:`jackal_sim2d.uwb`)."""

    tag_height: float = _param(0.78, "uwb_tag_height", "m, tag above the floor (= uwb_tag frame z in base_link)")
    tag_offset_x: float = _param(0.0, "uwb_tag_offset_x", "m, uwb_tag frame x in base_link")
    tag_offset_y: float = _param(0.0, "uwb_tag_offset_y", "m, uwb_tag frame y in base_link")
    max_range: float = _param(30.0, "uwb_max_range", "m, anchors farther than this (3-D) are not measured")
    range_sigma: float = _param(0.1, "uwb_range_sigma", "m, standard deviation of the Gaussian range noise")
    nlos_probability: float = _param(
        0.3, "uwb_nlos_probability", "probability that a measurement through a wall carries a NLOS bias")
    nlos_bias_mean: float = _param(0.3, "uwb_nlos_bias_mean", "m, mean of the exponential NLOS bias (> 0)")
    rate: float = _param(10.0, "uwb_rate", "Hz, ranging cycles (one range per anchor per cycle)")

    def __post_init__(self):
        _check_positive(self, "max_range", "rate", "nlos_bias_mean")
        _check_non_negative(self, "range_sigma")
        _require(0.0 <= self.nlos_probability <= 1.0, "uwb_nlos_probability",
                 f"must be in [0, 1], got {self.nlos_probability!r}")
        for attr in ("tag_height", "tag_offset_x", "tag_offset_y"):
            _require(math.isfinite(getattr(self, attr)), param_name(UwbConfig, attr), "must be a finite number")


@dataclass(frozen=True)
class SimConfig:
    """The whole simulation: physics step, spawn pose, doors, seeds and the parts' parameters."""

    physics_step: float = _param(0.01, "physics_step", "s of sim time per step (0.01: 100 Hz)")
    odom_rate: float = _param(50.0, "odom_rate", "Hz of /odom, tf odom->base_link and ground truth")
    spawn_x: float = _param(2.0, "x", "m, spawn position in the map frame (default: the centre of room W)")
    spawn_y: float = _param(15.0, "y", "m")
    spawn_yaw: float = _param(0.0, "yaw", "rad")
    closed_doors: Tuple[str, ...] = _param(
        (), "closed_doors", "door names or GlobalIds closed by a slab filling the opening, or 'all'")
    storey: str = _param(
        "", "storey", "storey the robot drives on (name or GlobalId; '' = the shared storey parameter, else "
        "the one with the most rooms); its floor is the plane z = 0")
    seed: int = _param(0, "seed", "seed of every random number (same seed, same run)")
    lift_ride_time: float = _param(
        6.0, "lift_ride_time", "s of sim time a ride of the simulated lift (/birs/lift) takes, door to door")
    lift_tolerance: float = _param(
        0.5, "lift_tolerance", "m, how far from the lift's spot a robot may stand when it calls the lift")
    robot: RobotConfig = field(default_factory=RobotConfig)
    odometry: OdometryNoise = field(default_factory=OdometryNoise)
    lidar: LidarConfig = field(default_factory=LidarConfig)
    uwb: UwbConfig = field(default_factory=UwbConfig)

    def __post_init__(self):
        _check_positive(self, "physics_step", "odom_rate", "lift_tolerance")
        _check_non_negative(self, "lift_ride_time")
        for attr in ("spawn_x", "spawn_y", "spawn_yaw"):
            _require(math.isfinite(getattr(self, attr)), param_name(SimConfig, attr), "must be a finite number")

    def steps_per(self, rate):
        """Physics steps between two outputs at ``rate`` Hz (at least 1)."""
        return max(1, int(round(1.0 / (rate * self.physics_step))))


_SECTIONS = {"robot": RobotConfig, "odometry": OdometryNoise, "lidar": LidarConfig, "uwb": UwbConfig}


def param_name(cls, attr):
    for f in fields(cls):
        if f.name == attr:
            return f.metadata.get("param", attr)
    raise AttributeError(attr)


def parameters():
    """(param name, default, doc) of every simulator parameter, in declaration order."""
    rows = []
    for cls in (SimConfig, *_SECTIONS.values()):
        for f in fields(cls):
            if "param" in f.metadata:
                rows.append((f.metadata["param"], f.default, f.metadata["doc"]))
    return rows


def parse_closed_doors(value):
    """closed_doors as given on the parameter server -> tuple of names.

    Accepts a list, ``"all"``, ``""`` or a comma/space separated string ``"D01, D05"``.
    """
    if value is None:
        return ()
    if isinstance(value, str):
        items = value.replace(",", " ").split()
    elif isinstance(value, (list, tuple)):
        items = [str(v).strip() for v in value]
    else:
        raise ConfigError(f"parameter closed_doors: expected a list of door names or 'all', got {value!r}")
    return tuple(i for i in items if i)


def _convert(name, kind, value):
    if kind is str:
        if not isinstance(value, (str, int, float)) or isinstance(value, bool):
            raise ConfigError(f"parameter {name}: expected a text, got {value!r}")
        return str(value).strip()
    if kind is bool:
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.strip().lower() in ("true", "false"):
            return value.strip().lower() == "true"
        raise ConfigError(f"parameter {name}: expected true or false, got {value!r}")
    if kind is int:
        if isinstance(value, bool) or not (isinstance(value, int) or (isinstance(value, float) and value.is_integer())):
            raise ConfigError(f"parameter {name}: expected an integer, got {value!r}")
        return int(value)
    if isinstance(value, bool):
        raise ConfigError(f"parameter {name}: expected a number, got {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"parameter {name}: expected a number, got {value!r}") from None
    if math.isnan(number):
        raise ConfigError(f"parameter {name}: expected a number, got NaN")
    return number


def _build(cls, params, used, sections=None):
    values = dict(sections or {})
    for f in fields(cls):
        name = f.metadata.get("param")
        if name is None or name not in params:
            continue
        used.add(name)
        if name == "closed_doors":
            values[f.name] = parse_closed_doors(params[name])
        else:
            values[f.name] = _convert(name, type(f.default), params[name])
    return cls(**values)


def from_params(params, base=None):
    """A SimConfig from a flat {param name: value} mapping (e.g. ``rospy.get_param("~")``).

    Missing names keep the defaults (or those of ``base``). Returns ``(config, unused_names)``
    so the caller can warn about misspelt parameters.
    """
    base = base or SimConfig()
    params = dict(params or {})
    used = set()
    merged = {}
    for attr, cls in _SECTIONS.items():
        current = getattr(base, attr)
        values = {f.name: getattr(current, f.name) for f in fields(cls)}
        merged[attr] = _build(cls, params, used, values)
    top = {f.name: getattr(base, f.name) for f in fields(SimConfig) if f.name not in _SECTIONS}
    top.update(merged)
    config = _build(SimConfig, params, used, top)
    return config, sorted(set(params) - used)


# -- YAML lists -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Anchor:
    """A UWB anchor (an equipment tag) at a fixed position in the map frame."""

    id: str
    name: str
    x: float  #: m
    y: float  #: m
    z: float  #: m above the floor of its storey
    #: the storey it hangs on (name or GlobalId); "" = the storey the simulation starts on
    storey: str = ""

    @property
    def position(self):
        return (self.x, self.y, self.z)


@dataclass(frozen=True)
class Obstacle:
    """An upright box that is not in the building model (moved furniture, a pallet...)."""

    name: str
    x: float  #: m, centre in the map frame
    y: float  #: m
    size_x: float  #: m, along the box's own x axis
    size_y: float  #: m
    yaw: float = 0.0  #: rad, box x axis from the map x axis
    height: float = 1.0  #: m, the box stands on the floor (z from 0 to height)
    material: str = "other"  #: one of OBSTACLE_MATERIALS; "glass" is invisible to the lidar
    #: the storey it stands on (name or GlobalId); "" = the storey the simulation starts on
    storey: str = ""


def _read_list(path, key):
    return read_yaml_list(path, key, ConfigError)


def _entry_fields(path, what, index, entry, required, optional):
    label = f"{path}: {what} {index + 1}"
    if not isinstance(entry, dict):
        raise ConfigError(f"{label}: expected a mapping with keys {', '.join(required)}, got {entry!r}")
    ident = entry.get("id", entry.get("name"))
    if ident is not None:
        label += f" ({ident})"
    unknown = sorted(set(map(str, entry)) - set(required) - set(optional))
    if unknown:
        raise ConfigError(f"{label}: unknown key(s) {', '.join(unknown)} "
                          f"(known: {', '.join(list(required) + list(optional))})")
    missing = [k for k in required if k not in entry]
    if missing:
        raise ConfigError(f"{label}: missing {', '.join(missing)}")
    return label


def _number(label, entry, key, default=None, positive=False):
    value = entry.get(key, default)
    try:
        if isinstance(value, bool):
            raise TypeError
        number = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{label}: {key} must be a number, got {value!r}") from None
    if not math.isfinite(number) or (positive and number <= 0):
        raise ConfigError(f"{label}: {key} must be a finite number{' > 0' if positive else ''}, got {value!r}")
    return number


def _storey(label, entry):
    value = entry.get("storey", "")
    if value is None or isinstance(value, (bool, list, dict)):
        raise ConfigError(f"{label}: storey must be a storey's name or GlobalId, got {value!r}")
    return str(value).strip()


def load_anchors(path):
    """UWB anchors from YAML: a list (or ``anchors:``) of {id, name?, x, y, z, storey?}."""
    anchors = []
    for i, entry in enumerate(_read_list(path, "anchors")):
        label = _entry_fields(path, "anchor", i, entry, ("id", "x", "y", "z"), ("name", "storey"))
        anchor_id = str(entry["id"]).strip()
        if not anchor_id:
            raise ConfigError(f"{label}: id must not be empty")
        if any(a.id == anchor_id for a in anchors):
            raise ConfigError(f"{label}: duplicate anchor id {anchor_id!r}")
        anchors.append(Anchor(anchor_id, str(entry.get("name", anchor_id)), _number(label, entry, "x"),
                              _number(label, entry, "y"), _number(label, entry, "z"), _storey(label, entry)))
    return anchors


def load_obstacles(path):
    """Extra obstacles from YAML: a list (or ``obstacles:``) of boxes, see :class:`Obstacle`."""
    obstacles = []
    for i, entry in enumerate(_read_list(path, "obstacles")):
        label = _entry_fields(path, "obstacle", i, entry, ("name", "x", "y", "size_x", "size_y"),
                              ("yaw", "height", "material", "storey"))
        material = str(entry.get("material", Obstacle.material)).strip().lower()
        if material not in OBSTACLE_MATERIALS:
            raise ConfigError(f"{label}: material must be one of {', '.join(OBSTACLE_MATERIALS)}, "
                              f"got {entry.get('material')!r}")
        obstacles.append(Obstacle(
            name=str(entry["name"]), x=_number(label, entry, "x"), y=_number(label, entry, "y"),
            size_x=_number(label, entry, "size_x", positive=True), size_y=_number(label, entry, "size_y", positive=True),
            yaw=_number(label, entry, "yaw", 0.0), height=_number(label, entry, "height", Obstacle.height, positive=True),
            material=material, storey=_storey(label, entry)))
    return obstacles


def load_robots(path):
    """A fleet from YAML (birs_planner.planning.fleet.load_fleet): [(name, (x, y, yaw))]."""
    try:
        return load_fleet(path)
    except FleetFileError as exc:
        raise ConfigError(str(exc)) from None


def _main():
    for name, default, doc in parameters():
        shown = "''" if default == () else repr(round(default, 6) if isinstance(default, float) else default)
        print(f"{name:28s} {shown:>12s}  {doc}")


if __name__ == "__main__":
    _main()
