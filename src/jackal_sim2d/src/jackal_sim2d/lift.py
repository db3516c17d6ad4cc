"""The simulated lift behind /birs/lift (birs_msgs/RideLift): a robot standing at a lift's spot
rides it to another storey of the Simulation.

    lifts = LiftControl(ride_time=6.0, tolerance=0.5)
    ride = lifts.call(sim, "jackal1", "lift1", "Level 1", "Level 2", (61.5, 15.0))  # LiftError?
    ...                         # the simulation loop, after every step:
    lifts.update(sim)           # the Ride that arrived at this step, or None
    ride.done.wait()            # the caller of /birs/lift, in its own thread

A ride goes idle -> riding (until sim time ``until``) -> arrived -> idle. While it rides the
robot is held still (Simulation.hold: its commands are ignored) and its lidar keeps seeing the
storey it left; at ``until`` the world becomes the destination's (Simulation.set_storey), the
robot at the same x, y, yaw, and it is released. One car moves at a time: the fleet shares the
one storey the world is of, so a second call during a ride is refused.

Every call and ``update`` run under the caller's simulation lock; ``Ride.done`` (a
threading.Event) is what the caller's service thread waits on, outside it.
"""
from dataclasses import dataclass, field
import math
import threading
from typing import Optional

#: s of sim time: a ride ends at the first step at or after its end (float steps).
_TIME_EPSILON = 1e-9


class LiftError(ValueError):
    """A call the lift refuses; the message says why."""


@dataclass
class Ride:
    """One ride of the simulated lift."""

    robot: str  #: the robot's name in the simulation ("" = the lone robot)
    lift: str
    from_storey: str
    to_storey: str
    started: float  #: s of sim time
    until: float  #: s of sim time: it arrives at the first step at or after this
    state: str = "riding"  #: riding, then arrived
    arrived: Optional[float] = None  #: s of sim time
    done: threading.Event = field(default_factory=threading.Event, repr=False, compare=False)

    @property
    def ride_s(self):
        """How long the ride took (s of sim time; so far, while riding)."""
        return (self.arrived if self.arrived is not None else self.until) - self.started


def robot_named(sim, name):
    """The name in ``sim`` of the robot called ``name`` by the stack ("" or a lone robot's any
    name = the lone robot; "/jackal1/" = "jackal1"); LiftError naming the robots otherwise."""
    name = str(name or "").strip().strip("/")
    if len(sim.names) == 1 and sim.names[0] == "":
        return ""  # a lone robot has no name to mismatch
    if name in sim.names:
        return name
    what = f"no robot {name!r}" if name else "no robot named"
    raise LiftError(f"{what}: the simulation has robots {', '.join(sim.names)}")


def check_call(sim, robot, from_storey, to_storey, position, tolerance):
    """The destination's storey name if robot ``robot`` (its simulation name) may call the lift at
    ``position`` (x, y) from ``from_storey`` ("" = the storey it is on) to ``to_storey``, else
    LiftError saying why."""
    try:
        destination = sim.storeys.resolve(to_storey)
        origin = sim.storeys.resolve(from_storey) if str(from_storey or "").strip() else sim.storey
    except ValueError as exc:
        raise LiftError(str(exc)) from None
    if origin != sim.storey:
        raise LiftError(f"from_storey {from_storey!r}: the robot is on storey {sim.storey!r}")
    if destination == sim.storey:
        raise LiftError(f"to_storey {to_storey!r}: the robot is on that storey already")
    x, y = (float(v) for v in position)
    if not (math.isfinite(x) and math.isfinite(y)):
        raise LiftError(f"the lift's position ({x}, {y}) must be finite")
    rx, ry, _ = sim.member(robot).robot.pose
    distance = math.hypot(rx - x, ry - y)
    if distance > tolerance:
        raise LiftError(f"the robot stands {distance:.2f} m from the lift at ({x:.2f}, {y:.2f}); it must be "
                        f"within {tolerance:.2f} m to call it")
    return destination


class LiftControl:
    """The simulated lift of one Simulation (see the module docstring)."""

    def __init__(self, ride_time, tolerance):
        """``ride_time`` (s of sim time, >= 0) and ``tolerance`` (m) as SimConfig's
        lift_ride_time and lift_tolerance (which check them)."""
        self.ride_time = float(ride_time)
        self.tolerance = float(tolerance)
        self.ride = None  #: the Ride under way, None when the lift is idle

    def call(self, sim, robot, lift, from_storey, to_storey, position):
        """Start a ride of robot ``robot`` (as the stack names it, see robot_named) from the spot
        ``position`` (x, y); the Ride, or LiftError (nothing started) when the lift is busy or
        check_call refuses."""
        if self.ride is not None:
            r = self.ride
            raise LiftError(f"the lift is busy: robot {r.robot or '(lone)'} is riding lift {r.lift!r} "
                            f"to {r.to_storey!r} until t = {r.until:.1f} s")
        name = robot_named(sim, robot)
        destination = check_call(sim, name, from_storey, to_storey, position, self.tolerance)
        sim.hold(name)
        self.ride = Ride(name, str(lift), sim.storey, destination, sim.time, sim.time + self.ride_time)
        return self.ride

    def update(self, sim):
        """After a simulation step: the Ride that arrived now (the world is its destination's,
        the robot released, ``done`` set), else None."""
        ride = self.ride
        if ride is None or sim.time < ride.until - _TIME_EPSILON:
            return None
        sim.set_storey(ride.to_storey)  # no change if a /birs/storey message switched it already
        sim.hold(ride.robot, False)
        ride.state, ride.arrived = "arrived", sim.time
        self.ride = None
        ride.done.set()
        return ride
