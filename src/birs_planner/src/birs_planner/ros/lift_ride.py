"""The waypoint follower's lift rides (issue 37): drive-in is the route's leg; this is the rest.

1. ``/birs/lift_requests`` (birs_msgs/LiftRequest, latched) says the robot is at the lift (the
   merger stops merging its scans: it is between storeys; the operator page shows it);
2. the lift interface ``/birs/lift`` (birs_msgs/RideLift; the simulator has one) calls the car,
   the robot rides and gets out. Without one (a real site with no lift interface), the operator
   page asks the supervisor "robot at lift L1, take it to Level 2", who confirms on
   ``<robot ns>/confirm_lift`` (std_srvs/Trigger) once done;
3. ``/birs/set_storey`` switches the stack to the new storey, with the robot's pose there;
4. the ride ends once this follower's costmap is the new storey's and the localizer, started
   again there, is sure of the pose (two updates with a position sd within ~slow_pose_std, the
   robot standing still and asking for updates in place); the request is withdrawn.
"""
import math
import threading
import time

import rospy
from std_srvs.srv import Trigger, TriggerResponse

from birs_msgs.msg import LiftRequest
from birs_msgs.srv import RideLift, SetStorey
from birs_planner.navigation.drive import Cancelled
from birs_planner.ros import convert as rc
from birs_planner.ros.storey import SET_STOREY_SERVICE
from birs_planner.ros.wait import wait_for_service

LIFT_SERVICE = "/birs/lift"
REQUESTS_TOPIC = "/birs/lift_requests"
#: s to find the lift interface before asking a person instead
LIFT_SERVICE_WAIT = 2.0
#: s for the new storey's map to reach the follower after the switch
MAP_WAIT = 60.0
#: s to stand still for the localizer to be sure on the new storey (then it drives slowly anyway)
SETTLE_WAIT = 15.0
#: The pose spread after a ride in the car (it drove in and out at the same spot) and after a person
#: carried it (put down somewhere near the lift, facing anywhere).
RIDE_STD = (0.2, math.radians(10))
CARRIED_STD = (0.5, math.radians(60))


class LiftRider:
    """``pose()`` -> (x, y, yaw) on the map; ``map_storey()``: the storey of the costmap in use;
    ``on_storey(name)``: the follower is on that storey now (its room lookups); ``localization``:
    the drive loop's drive.LocalizationGate (its latest update and request_update); ``sure_std``:
    the position sd (m) under which the pose is good enough to drive on."""

    def __init__(self, robot, pose, map_storey, on_storey, frame_id, localization, sure_std):
        self.robot, self.pose, self.map_storey, self.on_storey, self.frame_id = robot, pose, map_storey, on_storey, frame_id
        self.localization, self.sure_std = localization, sure_std
        self.pub = rospy.Publisher(REQUESTS_TOPIC, LiftRequest, queue_size=5, latch=True)
        self.confirmed = threading.Event()
        self.waiting_for_person = False
        rospy.Service("confirm_lift", Trigger, self.on_confirm)

    def on_confirm(self, _req):
        if not self.waiting_for_person:
            return TriggerResponse(success=False, message=f"{self.robot or 'the robot'} is not waiting at a lift")
        self.confirmed.set()
        return TriggerResponse(success=True, message=f"{self.robot or 'the robot'}: lift ride confirmed")

    def announce(self, step, from_storey, active, message):
        msg = LiftRequest(robot=self.robot, lift=step.id, lift_name=step.name, from_storey=from_storey,
                          to_storey=step.storey, position=step.position, active=active, message=message)
        msg.header.stamp, msg.header.frame_id = rospy.Time.now(), self.frame_id
        self.pub.publish(msg)
        if message:
            rospy.loginfo("waypoint_follower: %s", message)

    def ride(self, step, from_storey, cancelled):
        """The ride of lift step ``step`` from ``from_storey``: "" once on step.storey, else why not."""
        who = self.robot or "robot"
        try:
            wait_for_service(LIFT_SERVICE, timeout=LIFT_SERVICE_WAIT)
            has_interface = True
        except rospy.ROSException:
            has_interface = False
        try:
            if has_interface:
                self.announce(step, from_storey, True, f"{who} riding lift {step.name} from {from_storey} to {step.storey}")
                r = rospy.ServiceProxy(LIFT_SERVICE, RideLift)(robot=self.robot, lift=step.id, from_storey=from_storey,
                                                              to_storey=step.storey, position=step.position)
                if not r.success:
                    return r.message
                std = RIDE_STD
            else:
                self.confirmed.clear()
                self.waiting_for_person = True
                self.announce(step, from_storey, True, f"{who} at lift {step.name} on {from_storey}: take it to "
                                                       f"{step.storey}, then confirm")
                while not self.confirmed.wait(0.2):
                    if cancelled():
                        raise Cancelled()
                std = CARRIED_STD
            return self.switch_storey(step, std, cancelled)
        except (rospy.ServiceException, rospy.ROSException) as exc:
            return f"lift interface unavailable: {exc}"
        finally:
            self.waiting_for_person = False
            self.announce(step, from_storey, False, "")

    def switch_storey(self, step, std, cancelled):
        """/birs/set_storey to the lift's storey, at the robot's x, y, yaw (in the car: the lift's spot
        when the pose is lost), then wait for the new costmap."""
        try:
            x, y, yaw = self.pose(timeout=1.0)
        except Exception:  # noqa: BLE001 - tf raises several types; the car's spot is as good
            x, y, yaw = step.position.x, step.position.y, 0.0
        cov = [0.0] * 36
        cov[0] = cov[7] = std[0] ** 2
        cov[35] = std[1] ** 2
        switched = rospy.Time.now()
        pose = rc.pose_with_covariance_stamped(self.frame_id, switched, (x, y, yaw), cov)
        wait_for_service(SET_STOREY_SERVICE, timeout=5.0)
        r = rospy.ServiceProxy(SET_STOREY_SERVICE, SetStorey)(storey=step.storey, has_pose=True, pose=pose,
                                                              transition=step.id, robot=self.robot)
        if not r.success:
            return r.message
        self.on_storey(r.storey)
        deadline = time.monotonic() + MAP_WAIT
        while self.map_storey() != r.storey:
            if cancelled():
                raise Cancelled()
            if time.monotonic() > deadline:
                return f"no map of storey {r.storey} after {MAP_WAIT:.0f} s"
            time.sleep(0.05)
        self.settle(switched.to_sec(), r.storey, cancelled)
        return ""

    def settle(self, switched, storey, cancelled):
        """Stand still until two localizer updates of scans after the switch are sure enough."""
        gate, sure, deadline = self.localization, set(), time.monotonic() + SETTLE_WAIT
        while gate.reports and len(sure) < 2:  # a localizer that reports nothing: nothing to wait for
            if cancelled():
                raise Cancelled()
            if time.monotonic() > deadline:
                rospy.logwarn("waypoint_follower: on storey %s the localizer is still unsure after %.0f s "
                              "(position sd %s m): driving on slowly", storey, SETTLE_WAIT, gate.std)
                return
            if gate.updated_at is not None and gate.updated_at > switched and gate.std <= self.sure_std:
                sure.add(gate.updated_at)
            gate.request_update()  # the localizer updates only after motion: ask for one in place
            time.sleep(0.25)
        if sure:
            rospy.loginfo("waypoint_follower: localized on storey %s (position sd %.2f m)", storey, gate.std)
