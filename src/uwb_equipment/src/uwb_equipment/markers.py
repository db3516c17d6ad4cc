"""RViz markers of located equipment: a sphere, a text label and a covariance ellipse each.

Imports message classes only (genpy), never rospy, so it is unit-testable without a master.
"""
import math

import numpy as np
from geometry_msgs.msg import Point, Quaternion, Vector3
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray


def covariance_ellipse(covariance, n_sigma=2.0, segments=48):
    """(segments + 1, 2) closed outline, relative to the centre, of the ``n_sigma`` ellipse of
    a 2x2 covariance (principal axes = eigenvectors, semi-axes = n_sigma sqrt(eigenvalues))."""
    cov = np.asarray(covariance, dtype=float).reshape(2, 2)
    if not np.isfinite(cov).all():
        raise ValueError(f"covariance must be finite, got {cov.ravel().tolist()}")
    eigenvalues, eigenvectors = np.linalg.eigh(0.5 * (cov + cov.T))
    semi_axes = n_sigma * np.sqrt(np.maximum(eigenvalues, 0.0))
    t = np.linspace(0.0, 2.0 * np.pi, segments + 1)
    return (eigenvectors @ (semi_axes[:, None] * np.vstack([np.cos(t), np.sin(t)]))).T


def _marker(kind, ns, index, frame_id, stamp, rgba):
    m = Marker(type=kind, ns=ns, id=index, action=Marker.ADD)
    m.header.frame_id = frame_id
    if stamp is not None:
        m.header.stamp = stamp
    m.pose.orientation = Quaternion(0.0, 0.0, 0.0, 1.0)
    m.color = ColorRGBA(*rgba)
    return m


def equipment_markers(equipment, frame_id="map", stamp=None, n_sigma=2.0):
    """MarkerArray for birs_msgs/Equipment messages, three markers each, in ``id`` order so the
    marker ids are stable: namespaces ``equipment`` (sphere), ``equipment_labels`` (name and
    standard deviations) and ``equipment_covariance`` (the ``n_sigma`` ellipse on the floor)."""
    markers = MarkerArray()
    for index, item in enumerate(sorted(equipment, key=lambda e: e.id)):
        p = item.position
        sphere = _marker(Marker.SPHERE, "equipment", index, frame_id, stamp, (0.1, 0.8, 0.2, 0.9))
        sphere.pose.position = Point(p.x, p.y, p.z)
        sphere.scale = Vector3(0.2, 0.2, 0.2)
        cov = np.asarray(item.covariance_xy, dtype=float).reshape(2, 2)
        sx, sy = (math.sqrt(max(v, 0.0)) for v in np.diag(cov))
        label = _marker(Marker.TEXT_VIEW_FACING, "equipment_labels", index, frame_id, stamp, (1.0, 1.0, 1.0, 1.0))
        label.pose.position = Point(p.x, p.y, p.z + 0.3)
        label.scale.z = 0.2
        label.text = f"{item.name or item.id} ({item.n_ranges} ranges, sd {sx:.2f}/{sy:.2f} m)"
        ellipse = _marker(Marker.LINE_STRIP, "equipment_covariance", index, frame_id, stamp, (0.2, 0.4, 1.0, 0.9))
        ellipse.scale.x = 0.02
        ellipse.pose.position = Point(p.x, p.y, 0.02)
        ellipse.points = [Point(x, y, 0.0) for x, y in covariance_ellipse(cov, n_sigma)]
        markers.markers += [sphere, label, ellipse]
    return markers
