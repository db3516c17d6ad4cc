"""rviz markers of map changes: a translucent cube over each change's bounding box and a label.

Imports message classes only (genpy), never rospy, so it is unit-testable without a master.
"""
from geometry_msgs.msg import Point, Vector3
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

#: new obstacle: red; missing element: blue.
COLOURS = {"new_obstacle": (0.9, 0.15, 0.1, 0.6), "missing_element": (0.1, 0.4, 0.95, 0.6)}
LABELS = {"new_obstacle": "new obstacle", "missing_element": "missing element"}
CUBE_HEIGHT = 0.5  #: metres (the changes are 2-D; the cube just has to be visible)


def change_markers(changes, frame_id="map", stamp=None):
    """MarkerArray for a list of ``bim.MapChange``: DELETEALL first, so cleared changes vanish."""
    out = MarkerArray()
    clear = Marker(action=Marker.DELETEALL)
    clear.header.frame_id = frame_id
    out.markers.append(clear)
    for i, c in enumerate(changes):
        colour = COLOURS.get(c.kind, (0.8, 0.8, 0.8, 0.6))
        cube = Marker(ns="map_changes", id=i, type=Marker.CUBE, action=Marker.ADD)
        text = Marker(ns="map_change_labels", id=i, type=Marker.TEXT_VIEW_FACING, action=Marker.ADD)
        for m in (cube, text):
            m.header.frame_id = frame_id
            if stamp is not None:
                m.header.stamp = stamp
            m.pose.orientation.w = 1.0
        cube.pose.position = Point(c.center[0], c.center[1], CUBE_HEIGHT / 2.0)
        cube.scale = Vector3(max(c.size[0], 0.05), max(c.size[1], 0.05), CUBE_HEIGHT)
        cube.color = ColorRGBA(*colour)
        text.pose.position = Point(c.center[0], c.center[1], CUBE_HEIGHT + 0.3)
        text.scale = Vector3(0.0, 0.0, 0.35)
        text.color = ColorRGBA(colour[0], colour[1], colour[2], 1.0)
        text.text = f"{c.id}: {LABELS.get(c.kind, c.kind)} {c.size[0]:.1f} x {c.size[1]:.1f} m"
        out.markers += [cube, text]
    return out
