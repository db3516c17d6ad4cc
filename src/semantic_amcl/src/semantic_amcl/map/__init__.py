"""The map side of localization: the grid as a sensor sees it, and ray casting in it.

* :class:`SensorMap` -- which cells stop a given sensor's beams (occupied and detectable);
* :class:`ReferenceCaster` -- exact Amanatides-Woo traversal, one ray at a time (ground truth);
* :class:`MarchCaster` -- the same answers for all rays at once in numpy (the fast path);
* :func:`distance_to_blocking` -- class-aware distance field of the likelihood-field model.
"""
from .distance_field import distance_to_blocking
from .raycast_march import MarchCaster
from .raycast_reference import ReferenceCaster, cast_ray
from .sensor_map import DEFAULT_TRANSPARENT_CLASSES, SensorMap

CASTERS = {"march": MarchCaster, "reference": ReferenceCaster}


def make_caster(smap, method="march", cache_dir=None):
    """A caster by name: ``march`` (fast, default) or ``reference`` (slow, exact)."""
    if method == "march":
        return MarchCaster(smap, cache_dir=cache_dir)
    if method == "reference":
        return ReferenceCaster(smap)
    raise ValueError(f"unknown ray casting method {method!r} (known: {', '.join(CASTERS)})")


__all__ = ["SensorMap", "ReferenceCaster", "MarchCaster", "cast_ray", "distance_to_blocking", "make_caster",
           "DEFAULT_TRANSPARENT_CLASSES", "CASTERS"]
