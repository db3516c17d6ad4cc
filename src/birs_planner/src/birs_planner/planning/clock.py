"""The one clock of the dates written to the BIRS database.

Every date the robot writes (a room's ``last_scan``, an equipment item's ``stamp``, a map
change's ``first_seen`` / ``last_seen``) is ``date(t)`` of a ROS time ``t``::

    date(t) = base + (t - origin)

* on a real robot (wall-clock ROS time) with no scenario date, ``base`` is the wall clock at
  ``origin``: the date is the wall-clock time itself;
* with a scenario's fixed ``now`` (the ``now`` parameter, e.g. ``2026-12-01``), ``base`` is that
  date: dates are ``now`` plus the time elapsed since the node started;
* in simulation (``use_sim_time``) ROS time counts seconds since the simulation started, so
  ``origin`` is 0 and ``base`` is ``now`` or, without it, the wall-clock time at which the
  simulation started. Sim time is never written as a 1970 date.

All nodes of one simulated launch therefore agree on every date.
"""
import datetime as _dt
import time

from birs_planner.bim import parse_time

_EPOCH = _dt.datetime(1970, 1, 1, tzinfo=_dt.timezone.utc)


class DateClock:
    """``date(t) = base + (t - origin)``; ``time_source()`` gives the current ``t``."""

    def __init__(self, base, origin, time_source):
        self.base = parse_time(base, "base date")
        self.origin = float(origin)
        self.time_source = time_source

    @classmethod
    def wall(cls):
        """Dates are the wall clock (no ROS, no scenario)."""
        return cls(_EPOCH, 0.0, time.time)

    @classmethod
    def fixed(cls, when):
        """Always the same date (a command-line ``--now``)."""
        return cls(when, 0.0, lambda: 0.0)

    @classmethod
    def for_ros(cls, now, ros_time, use_sim_time, wall_time=time.time):
        """The clock of a ROS node: ``now`` the scenario date ("" or None: none), ``ros_time`` a
        function giving ROS time in seconds (rospy.get_time), ``use_sim_time`` whether it is sim time."""
        t = ros_time()
        if use_sim_time:
            base = parse_time(now, "now") if now else _EPOCH + _dt.timedelta(seconds=wall_time() - t)
            return cls(base, 0.0, ros_time)
        if now:
            return cls(parse_time(now, "now"), t, ros_time)
        return cls(_EPOCH, 0.0, ros_time)

    def date(self, t):
        """The database date of ROS time ``t`` (seconds)."""
        return self.base + _dt.timedelta(seconds=float(t) - self.origin)

    def now(self):
        return self.date(self.time_source())


def ros_date_clock(get_param, get_time, search_param=None):
    """The clock of a ROS node from its parameters: ``~now``, else the launch's shared ``now`` (the
    nearest one up the node's namespaces when ``search_param`` is rospy.search_param: a node
    pushed into a robot's namespace still finds the launch's date); ``/use_sim_time``.
    ``get_param`` is rospy.get_param, ``get_time`` rospy.get_time."""
    return DateClock.for_ros(scenario_date(get_param, search_param), get_time, bool(get_param("/use_sim_time", False)))


def scenario_date(get_param, search_param=None):
    """The ``now`` parameter a node sees (see ros_date_clock); "" for none."""
    shared = search_param("now") if search_param is not None else None
    return str(get_param("~now", "") or get_param(shared or "now", "") or "").strip()

