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


def read_yaml_list(path, key, error=ValueError):
    """The list a YAML file holds, bare or as its single key ``key`` ([] for an empty file);
    ``error`` (an exception class) names the file and, for bad YAML, the line."""
    import yaml  # here: most users of this module never read a file
    try:
        with open(path, encoding="utf-8") as stream:
            data = yaml.safe_load(stream)
    except OSError as exc:
        raise error(f"{path}: cannot read {key} file: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1})" if mark is not None else ""
        raise error(f"{path}: not valid YAML{where}") from None
    if data is None:
        return []
    if isinstance(data, dict):
        if set(data) != {key}:
            raise error(f"{path}: expected a list, or a mapping with the single key '{key}', "
                        f"got keys {sorted(map(str, data))}")
        data = data[key] or []
    if not isinstance(data, list):
        raise error(f"{path}: expected a list of {key}, got {type(data).__name__}")
    return data
