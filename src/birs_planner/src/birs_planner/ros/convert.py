"""Conversions between the BIRS core types and ROS messages.

Imports message classes only (genpy), never rospy, so it is unit-testable without a master.
Every node uses these; no node builds these messages by hand.
"""
import math

import genpy
import numpy as np
from geometry_msgs.msg import (Point, Point32, Polygon, Pose, PoseArray, PoseStamped, PoseWithCovarianceStamped,
                               Quaternion, TransformStamped, Vector3)
from nav_msgs.msg import MapMetaData, OccupancyGrid, Path

from birs_msgs.msg import Door as DoorMsg
from birs_msgs.msg import Equipment as EquipmentMsg
from birs_msgs.msg import MapChange as MapChangeMsg
from birs_msgs.msg import Mission as MissionMsg
from birs_msgs.msg import RoomCoverage as RoomCoverageMsg
from birs_msgs.msg import RoomVisit as RoomVisitMsg
from birs_msgs.msg import Passage as PassageMsg
from birs_msgs.msg import RobotStatus
from birs_msgs.msg import Room as RoomMsg
from birs_msgs.msg import SemanticMap, SemanticStep, Transition
from birs_msgs.msg import Weights as WeightsMsg

from birs_planner import bim

from birs_planner.planning import fleet
from birs_planner.grid.gridmap import GridMap
from birs_planner.model import transitions
from birs_planner.model.weights import Weights


# -- small geometry helpers ---------------------------------------------------------------------
def yaw_to_quaternion(yaw):
    return Quaternion(0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))


def quaternion_to_yaw(q):
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def pose_xyyaw(x, y, yaw):
    return Pose(position=Point(float(x), float(y), 0.0), orientation=yaw_to_quaternion(float(yaw)))


def transform_stamped(parent, child, stamp, x, y, yaw, z=0.0):
    """TransformStamped parent -> child: a planar pose (x, y, yaw) at height ``z``."""
    t = TransformStamped()
    t.header.stamp, t.header.frame_id, t.child_frame_id = stamp, parent, child
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = x, y, z
    t.transform.rotation = yaw_to_quaternion(yaw)
    return t


def pose_with_covariance_stamped(frame_id, stamp, xyyaw, covariance):
    """PoseWithCovarianceStamped of a planar pose with its 6 x 6 row-major ``covariance``."""
    out = PoseWithCovarianceStamped()
    out.header.frame_id, out.header.stamp = frame_id, stamp
    out.pose.pose = pose_xyyaw(*xyyaw)
    out.pose.covariance = covariance
    return out


def pose_array(header, poses):
    """PoseArray of planar poses [(x, y, yaw)] (a particle cloud)."""
    return PoseArray(header=header, poses=[pose_xyyaw(x, y, a) for x, y, a in poses])


def pose_to_xyyaw(pose):
    return pose.position.x, pose.position.y, quaternion_to_yaw(pose.orientation)


# -- grids ----------------------------------------------------------------------------------------
# The cell arrays of grid messages are numpy arrays both ways: nodes publish and subscribe with
# rospy.numpy_msg(type), so a map goes over the wire as one block of bytes. (As Python lists a
# 12 M cell map costs 8 bytes a cell in every node that holds it, and seconds to pack and
# unpack.) Plain message types still work with these arrays, only slower.
def map_metadata(grid, stamp=None):
    info = MapMetaData()
    if stamp is not None:
        info.map_load_time = stamp
    info.resolution = float(grid.resolution)
    info.width, info.height = grid.width, grid.height
    info.origin = pose_xyyaw(grid.origin[0], grid.origin[1], grid.origin_yaw)
    return info


def gridmap_to_occupancy_grid(grid, frame_id="map", stamp=None, msg_type=OccupancyGrid):
    """``msg_type``: OccupancyGrid or rospy.numpy_msg(OccupancyGrid) (see above)."""
    msg = msg_type()
    msg.header.frame_id = frame_id
    if stamp is not None:
        msg.header.stamp = stamp
    msg.info = map_metadata(grid, stamp)
    msg.data = np.ascontiguousarray(grid.occupancy, dtype=np.int8).ravel()
    return msg


def gridmap_to_semantic_map(grid, frame_id="map", stamp=None, msg_type=SemanticMap, storey=""):
    msg = msg_type(storey=storey)
    msg.header.frame_id = frame_id
    if stamp is not None:
        msg.header.stamp = stamp
    msg.info = map_metadata(grid, stamp)
    msg.occupancy = np.ascontiguousarray(grid.occupancy, dtype=np.int8).ravel()
    msg.classes = grid.classes.ravel().tobytes()
    msg.class_names = list(grid.class_names)
    return msg


#: Cell values of the class map for rviz's "costmap" colour scheme, one colour per material and
#: none the magenta (100) of the room outlines: concrete blue (1), drywall orange (-65 = 191 on
#: the red-yellow ramp), glass cyan (99), doors yellow (-3), furniture green (110), other red
#: (98); free cells (0) are transparent.
CLASS_MAP_VALUES = {"free": 0, "concrete": 1, "drywall": -65, "glass": 99, "door": -3, "furniture": 110, "other": 98}


def gridmap_to_class_map(grid, frame_id="map", stamp=None, msg_type=OccupancyGrid):
    """nav_msgs/OccupancyGrid picture of the material classes of occupied cells (for rviz)."""
    lut = np.array([CLASS_MAP_VALUES.get(n, CLASS_MAP_VALUES["other"]) for n in grid.class_names], dtype=np.int8)
    values = lut[grid.classes]
    values[grid.occupancy < 50] = 0
    msg = gridmap_to_occupancy_grid(grid, frame_id, stamp, msg_type)
    msg.data = values.ravel()
    return msg


def _check_size(n, info, what):
    if n != info.width * info.height:
        raise ValueError(f"{what}: {n} cells for a {info.width} x {info.height} map")


def _cells(values, dtype):
    """A writable array of its own from a message's cells (numpy view of the message buffer,
    bytes, or a list): the message and its buffer can then be dropped."""
    if isinstance(values, (bytes, bytearray)):
        return np.frombuffer(values, dtype=dtype).copy()
    return np.array(values, dtype=dtype)


def occupancy_grid_to_gridmap(msg):
    _check_size(len(msg.data), msg.info, "OccupancyGrid.data")
    occ = _cells(msg.data, np.int8).reshape(msg.info.height, msg.info.width)
    o = msg.info.origin
    return GridMap(occ, msg.info.resolution, (o.position.x, o.position.y), origin_yaw=quaternion_to_yaw(o.orientation))


def semantic_map_to_gridmap(msg):
    _check_size(len(msg.occupancy), msg.info, "SemanticMap.occupancy")
    classes = _cells(msg.classes, np.uint8)
    _check_size(classes.size, msg.info, "SemanticMap.classes")
    shape = (msg.info.height, msg.info.width)
    o = msg.info.origin
    return GridMap(_cells(msg.occupancy, np.int8).reshape(shape), msg.info.resolution,
                   (o.position.x, o.position.y), classes.reshape(shape),
                   list(msg.class_names), quaternion_to_yaw(o.orientation))


# -- building ---------------------------------------------------------------------------------------
def room_to_msg(building, room, curtain_wall_ids=None):
    return RoomMsg(
        id=room.id, name=room.name, long_name=room.long_name, storey=room.storey,
        center=Point(room.center[0], room.center[1], 0.0), area_m2=room.area_m2,
        footprint=Polygon([Point32(x, y, 0.0) for x, y in room.footprint]),
        wall_ids=list(room.wall_ids), wall_materials=building.wall_materials(room),
        has_curtain_wall=building.has_curtain_wall(room, curtain_wall_ids),
        last_scan=bim.format_time(room.last_scan), last_scan_by=room.last_scan_by, hazard_level=room.hazard_level,
        construction_activity=room.construction_activity, equipment_ids=list(room.equipment_ids),
        coverage=_or_unmeasured(room.coverage))


def door_to_msg(door):
    return DoorMsg(
        id=door.id, name=door.name, storey=door.storey, center=Point(*door.center),
        swing_direction=Vector3(door.swing_direction[0], door.swing_direction[1], 0.0),
        operation_type=door.operation_type, has_swing=door.has_swing, width=door.width,
        back_room_id=door.back_room, swing_room_id=door.swing_room)


def passage_to_msg(passage):
    return PassageMsg(
        id=passage.id, name=passage.name, kind=passage.kind, storey=passage.storey,
        center=Point(passage.center[0], passage.center[1], 0.0),
        normal=Vector3(passage.normal[0], passage.normal[1], 0.0), width=passage.width,
        room_a_id=passage.room_a, room_b_id=passage.room_b)


def transition_to_msg(t):
    return Transition(id=t.id, name=t.name, kind=t.kind, position=Point(t.position[0], t.position[1], 0.0),
                      storeys=list(t.storeys), passable=bool(t.passable), source=t.source)


def transition_from_msg(m):
    return transitions.Transition(id=m.id, name=m.name, kind=m.kind, position=(m.position.x, m.position.y),
                                  storeys=list(m.storeys), passable=m.passable, source=m.source)


def building_from_get_building(response):
    """(Building, active storey name) from a birs_msgs/GetBuilding response.

    What a node that does not read the building file itself (follower, GUI, locator, merger)
    needs of it: rooms with their storeys and site knowledge, doors, passages, storeys, changes.
    Room lookups then go through the model (``Building.room_at``) like everywhere else.
    """
    b = bim.Building(name=response.name, source=response.source,
                     storeys=[bim.Storey(id=name, name=name) for name in response.storeys])
    for m in response.rooms:
        b.rooms.append(bim.Room(
            id=m.id, name=m.name, long_name=m.long_name, storey=m.storey,
            footprint=[(p.x, p.y) for p in m.footprint.points], center=(m.center.x, m.center.y),
            area_m2=m.area_m2, wall_ids=list(m.wall_ids),
            last_scan=_opt_time_text(m.last_scan, "last_scan"), last_scan_by=m.last_scan_by,
            hazard_level=m.hazard_level or "none", construction_activity=m.construction_activity,
            equipment_ids=list(m.equipment_ids), coverage=_measured(m.coverage)))
    for m in response.doors:
        b.doors.append(bim.Door(
            id=m.id, name=m.name, storey=m.storey, center=(m.center.x, m.center.y, m.center.z),
            swing_direction=(m.swing_direction.x, m.swing_direction.y), operation_type=m.operation_type,
            width=m.width, back_room=m.back_room_id, swing_room=m.swing_room_id))
    for m in response.passages:
        b.passages.append(bim.Passage(
            id=m.id, name=m.name, kind=m.kind, storey=m.storey, center=(m.center.x, m.center.y),
            normal=(m.normal.x, m.normal.y), width=m.width, room_a=m.room_a_id, room_b=m.room_b_id))
    b.changes = [change_from_msg(c) for c in response.changes]
    return b, response.active_storey


def equipment_to_msg(item):
    msg = EquipmentMsg(id=item.id, name=item.name, room_id=item.room_id, position=Point(*item.position),
                       covariance_xy=list(item.covariance_xy), n_ranges=int(item.n_ranges), source=item.source,
                       quality=item.quality, robots=list(item.robots))
    _set_time(msg.stamp, item.stamp)
    return msg


def equipment_from_msg(msg, date_of_stamp=None):
    """``date_of_stamp``: ROS time (s) -> database date (a clock.DateClock's ``date``); default:
    the stamp is already one (seconds since 1970)."""
    stamp = _time_from_msg(msg.stamp)
    if stamp is not None and date_of_stamp is not None:
        stamp = date_of_stamp(msg.stamp.secs + msg.stamp.nsecs * 1e-9)
    values = (msg.position.x, msg.position.y, msg.position.z, *msg.covariance_xy)
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"equipment {msg.id!r}: position and covariance must be finite numbers")
    if not msg.id.strip():
        raise ValueError("equipment id must not be empty")
    return bim.Equipment(id=msg.id.strip(), name=msg.name, position=(msg.position.x, msg.position.y, msg.position.z),
                         room_id=msg.room_id, covariance_xy=tuple(msg.covariance_xy), n_ranges=msg.n_ranges,
                         source=msg.source or "manual", stamp=stamp,
                         robots=[fleet.check_robot_name(r, "equipment robots") for r in msg.robots])


def change_to_msg(change):
    msg = MapChangeMsg(id=change.id, kind=bim.CHANGE_KINDS.index(change.kind),
                       center=Point(change.center[0], change.center[1], 0.0),
                       size=Vector3(change.size[0], change.size[1], 0.0), room_id=change.room_id,
                       cells=int(change.cells), seen_by=list(change.seen_by))
    for attr in ("first_seen", "last_seen"):
        _set_time(getattr(msg, attr), getattr(change, attr))
    return msg


def _set_time(stamp, when):
    if when is not None:
        t = when.timestamp()
        stamp.secs = int(math.floor(t))
        stamp.nsecs = int(round((t - math.floor(t)) * 1e9)) % 1000000000


def _time_from_msg(stamp):
    import datetime as dt
    if not (stamp.secs or stamp.nsecs):
        return None
    return dt.datetime.fromtimestamp(stamp.secs + stamp.nsecs * 1e-9, dt.timezone.utc)


def change_from_msg(msg):
    if msg.kind >= len(bim.CHANGE_KINDS):
        raise ValueError(f"map change {msg.id!r}: unknown kind {msg.kind}")
    values = (msg.center.x, msg.center.y, msg.size.x, msg.size.y)
    if not all(math.isfinite(v) for v in values) or msg.size.x < 0 or msg.size.y < 0:
        raise ValueError(f"map change {msg.id!r}: centre and size must be finite (size >= 0)")
    if not msg.id.strip():
        raise ValueError("map change id must not be empty")
    return bim.MapChange(id=msg.id.strip(), kind=bim.CHANGE_KINDS[msg.kind], center=(msg.center.x, msg.center.y),
                         size=(msg.size.x, msg.size.y), room_id=msg.room_id, cells=int(msg.cells),
                         first_seen=_time_from_msg(msg.first_seen), last_seen=_time_from_msg(msg.last_seen),
                         seen_by=fleet.robot_names(list(msg.seen_by), f"map change {msg.id!r} seen_by"))


def weights_to_msg(weights):
    return WeightsMsg(**weights.to_dict())


def weights_from_msg(msg):
    """Raises ValueError (naming the weight) for negative, NaN or misordered values."""
    return Weights.from_dict({name: getattr(msg, name) for name in Weights.names()})


def route_to_msgs(route, frame_id="map", stamp=None):
    """(SemanticStep list, nav_msgs/Path of waypoints) of a planner Route."""
    kinds = {"room": SemanticStep.ROOM, "door": SemanticStep.DOOR, "passage": SemanticStep.PASSAGE,
             "lift": SemanticStep.LIFT}
    steps = []
    for s in route.steps:
        steps.append(SemanticStep(kind=kinds[s.kind], id=s.id, name=s.name,
                                  position=Point(s.position[0], s.position[1], 0.0), weight=s.weight,
                                  pushed=bool(s.pushed), passage_kind=s.passage_kind, storey=s.storey))
    path = Path()
    path.header.frame_id = frame_id
    if stamp is not None:
        path.header.stamp = stamp
    positions = route.waypoints
    for i, (x, y) in enumerate(positions):
        nx, ny = positions[min(i + 1, len(positions) - 1)]
        yaw = math.atan2(ny - y, nx - x) if (nx, ny) != (x, y) else 0.0
        ps = PoseStamped(pose=pose_xyyaw(x, y, yaw))
        ps.header = path.header
        path.poses.append(ps)
    return steps, path


# -- fleet ------------------------------------------------------------------------------------------
def robot_state_from_msg(msg):
    """fleet.RobotState of a birs_msgs/RobotStatus (a follower's, or an entry of /birs/fleet)."""
    return fleet.RobotState(robot=msg.robot, x=msg.pose.x, y=msg.pose.y, yaw=msg.pose.theta, room_id=msg.room_id,
                            state=msg.state, detail=msg.detail, goal_room=msg.goal_room,
                            route_links=list(msg.route_links), route_rooms=list(msg.route_rooms), holding=msg.holding,
                            stamp=msg.header.stamp.to_sec())


def robot_state_to_msg(state, frame_id, holding_name=None):
    """birs_msgs/RobotStatus of a fleet.RobotState, stamped when it last reported;
    ``holding_name``: the name to show for the passage it holds (default its id)."""
    msg = RobotStatus(robot=state.robot, room_id=state.room_id, state=state.state, detail=state.detail,
                      goal_room=state.goal_room, route_links=list(state.route_links),
                      route_rooms=list(state.route_rooms), holding=holding_name or state.holding)
    msg.header.stamp = genpy.Time.from_sec(max(0.0, state.stamp))
    msg.header.frame_id = frame_id
    msg.pose.x, msg.pose.y, msg.pose.theta = state.x, state.y, state.yaw
    return msg


# -- missions ---------------------------------------------------------------------------------------
#: A float field's value for "not measured" (None in the model).
UNMEASURED = -1.0
_MISSION_QUALITY = ("position_std_mean", "position_std_max", "error_mean", "error_max")


def _or_unmeasured(value):
    return UNMEASURED if value is None else float(value)


def _measured(value):
    return None if value < 0 or not math.isfinite(value) else float(value)


def _opt_time_text(text, what):
    return bim.parse_time(text, what) if text else None


def mission_to_msg(mission):
    return MissionMsg(
        id=mission.id, robot=mission.robot, kind=mission.kind, goal=mission.goal, outcome=mission.outcome,
        message=mission.message, started=bim.format_time(mission.started), ended=bim.format_time(mission.ended),
        distance_m=mission.distance_m,
        visits=[RoomVisitMsg(v.room_id, bim.format_time(v.entered), bim.format_time(v.exited))
                for v in mission.visits],
        coverage=[RoomCoverageMsg(c.room_id, c.mission, c.total) for c in mission.coverage],
        **{k: _or_unmeasured(getattr(mission, k)) for k in _MISSION_QUALITY})


def mission_from_msg(msg):
    """bim.Mission from a birs_msgs/Mission; ValueError (naming the field) for a bad one."""
    if msg.kind not in bim.MISSION_KINDS:
        raise ValueError(f"mission kind {msg.kind!r} is not one of {', '.join(bim.MISSION_KINDS)}")
    if msg.outcome not in bim.MISSION_OUTCOMES:
        raise ValueError(f"mission outcome {msg.outcome!r} is not one of {', '.join(bim.MISSION_OUTCOMES)}")
    if not msg.id.strip() or any(c.isspace() for c in msg.id):
        raise ValueError(f"mission id {msg.id!r} must be a non-empty word")
    for c in msg.coverage:
        if not (0.0 <= c.mission <= 1.0 and 0.0 <= c.total <= 1.0):
            raise ValueError(f"coverage of room {c.room_id!r} must be fractions in [0, 1], got "
                             f"{c.mission} / {c.total}")
    if not (msg.distance_m >= 0 and math.isfinite(msg.distance_m)):
        raise ValueError(f"mission distance_m must be finite and >= 0, got {msg.distance_m}")
    return bim.Mission(
        id=msg.id, robot=fleet.check_robot_name(msg.robot, "mission robot", empty_ok=True), kind=msg.kind,
        goal=msg.goal, outcome=msg.outcome, message=msg.message,
        started=_opt_time_text(msg.started, "started"), ended=_opt_time_text(msg.ended, "ended"),
        distance_m=msg.distance_m,
        visits=[bim.RoomVisit(v.room_id, _opt_time_text(v.entered, "entered"), _opt_time_text(v.exited, "exited"))
                for v in msg.visits],
        coverage=[bim.RoomCoverage(c.room_id, c.mission, c.total) for c in msg.coverage],
        **{k: _measured(getattr(msg, k)) for k in _MISSION_QUALITY})
