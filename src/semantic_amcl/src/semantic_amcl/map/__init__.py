"""The map side of localization: the grid as a sensor sees it, and ray casting in it.

* :class:`SensorMap` -- which cells stop a given sensor's beams (occupied and detectable);
* :class:`ReferenceCaster` -- exact Amanatides-Woo traversal, one ray at a time (ground truth);
* :class:`NativeCaster` -- the same answers, in C with safe jumps (the fast path, default);
* :class:`MarchCaster` -- the same answers for all rays at once in pure numpy;
* :func:`distance_to_blocking` -- class-aware distance field of the likelihood-field model.
"""
from .distance_field import distance_to_blocking
from .raycast_march import MarchCaster
from .raycast_native import NativeCaster
from .raycast_reference import ReferenceCaster, cast_ray
from .sensor_map import DEFAULT_TRANSPARENT_CLASSES, SensorMap

CASTERS = {"native": NativeCaster, "march": MarchCaster, "reference": ReferenceCaster}


def make_caster(smap, method="native", cache_dir=None):
    """A caster by name: ``native`` (C, default), ``march`` (numpy) or ``reference`` (slow); all exact."""
    if method == "reference":  # no tables
        return CASTERS[method](smap)
    if method in CASTERS:
        return CASTERS[method](smap, cache_dir=cache_dir)
    raise ValueError(f"unknown ray casting method {method!r} (known: {', '.join(CASTERS)})")


__all__ = ["SensorMap", "ReferenceCaster", "MarchCaster", "NativeCaster", "cast_ray", "distance_to_blocking", "make_caster",
           "DEFAULT_TRANSPARENT_CLASSES", "CASTERS"]
