"""Parameter dataclasses from a parameter source (e.g. the ROS parameter server), without rospy.

Nodes pass ``get = lambda name, default: rospy.get_param("~" + name, default)``.
"""
import dataclasses
import os


def ros_home():
    """``$ROS_HOME``, or ROS's own default ``~/.ros`` when it is unset or empty."""
    return os.environ.get("ROS_HOME") or os.path.join(os.path.expanduser("~"), ".ros")


def dataclass_from_params(cls, get, none_if_zero=()):
    """``cls`` with each field read as ``get(field_name, default)``.

    Numbers take the field default's type (an int parameter given as 3.0 stays an int); tuple
    fields accept a list or a space-separated string; fields in ``none_if_zero`` (whose default
    is None) read 0 or less as None. The dataclass's own checks then validate the values.
    """
    values = {}
    for f in dataclasses.fields(cls):
        default = getattr(cls(), f.name)
        value = get(f.name, default if default is not None else 0.0)
        if f.name in none_if_zero and (value is None or float(value) <= 0):
            value = None
        elif isinstance(default, tuple):
            value = tuple(value.split()) if isinstance(value, str) else tuple(value)
        elif isinstance(default, (int, float)) and not isinstance(default, bool):
            value = type(default)(value)
        values[f.name] = value
    return cls(**values)


def active_storey_param(get_param):
    """The storey a node works on as configured: its private ``~storey`` if set, else the shared
    ``storey`` parameter every BIRS launch file sets, else "" (the building's default: the
    storey with the most rooms, see ``Building.storey``). ``get_param`` is ``rospy.get_param``."""
    own = str(get_param("~storey", "") or "").strip()
    return own or str(get_param("storey", "") or "").strip()
