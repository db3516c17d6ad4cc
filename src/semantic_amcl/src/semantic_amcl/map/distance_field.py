"""Class-aware distance field for the likelihood-field model.

ROS amcl's ``map_update_cspace`` computes, for every cell, the distance to the nearest
occupied cell centre up to ``laser_likelihood_max_dist``. Here only the cells that stop the
sensor's beams count (:attr:`SensorMap.blocking`): a lidar end point next to a glass wall is
*not* explained by the glass, since the lidar does not see it. With no transparent class
this is exactly amcl's field.
"""
import numpy as np


def distance_to_blocking(smap, max_dist):
    """(H, W) float32 metres from each cell centre to the nearest blocking cell centre, capped at ``max_dist``."""
    from scipy import ndimage
    max_dist = float(max_dist)
    if not smap.blocking.any():
        return np.full(smap.shape, max_dist, dtype=np.float32)
    dist = ndimage.distance_transform_edt(~smap.blocking) * float(smap.resolution)
    return np.minimum(dist, max_dist).astype(np.float32)
