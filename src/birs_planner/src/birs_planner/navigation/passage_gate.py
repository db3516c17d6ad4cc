"""Narrow passages reserved on approach (birs_planner.planning.fleet): before a robot drives
into a narrow door or passage it asks the planner server for it and, while another robot holds
it, waits where it is; once far enough past it, it gives it back.

No ROS: ``reserve(link, release=False)`` is the follower's /birs/reserve_passage call (its
response: granted, narrow, holder; None when the server is unreachable), ``now()`` the clock (s).
"""
import math

from birs_planner.navigation.astar import PathError


class Passages:
    """The passage this robot holds (``status["holding"]``, a traffic.Status) and its gates."""

    def __init__(self, robot, params, reserve, status, now, log):
        self.robot = robot
        self.params = params  # FollowerParams: passage_approach_distance, passage_wait_timeout
        self.reserve = reserve
        self.status = status
        self.now = now
        self.log = log

    def release(self):
        """Give back the passage this robot holds, if any."""
        if self.status["holding"]:
            self.reserve(self.status["holding"], release=True)
            self.status.set(holding="")

    def goal_ended(self, publish_status):
        """However a goal ends, the others may use its passages and goal room again."""
        if self.robot:
            self.reserve("", release=True)
        self.status.set("idle", detail="", goal_room="", route=[], holding="")
        if self.robot:
            publish_status()

    def gate(self, step, waited):
        """A drive_to gate for the leg to the narrow passage ``step``: within
        passage_approach_distance of it the robot asks for it and stops while another robot holds
        it (seconds stopped are added to waited["s"]); PathError after passage_wait_timeout. A
        lone robot, a wide passage or an unreachable planner server never stops it."""
        return PassageGate(self, step, waited)


class PassageGate:
    """``gate(x, y)``: may the robot at (x, y) drive on? ``holder``: the robot holding the passage
    while the gate is shut."""

    def __init__(self, passages, step, waited):
        self.passages = passages
        self.step = step
        self.waited = waited
        self.granted = not passages.robot
        self.asked = None
        self.since = None
        self.holder = ""

    def __call__(self, x, y):
        p, step = self.passages, self.step
        if self.granted:
            return True
        if math.hypot(x - step.position.x, y - step.position.y) > p.params.passage_approach_distance:
            return True
        now = p.now()
        if self.asked is None or now - self.asked >= 0.5:
            self.asked = now
            if p.status["holding"] and p.status["holding"] != step.id:
                p.release()  # one passage at a time: no two robots wait on each other
            answer = p.reserve(step.id)
            if answer is None or answer.granted:
                self.granted = True
                if answer is not None and answer.narrow:
                    p.status.set(holding=step.id)
                p.status.set("driving", detail="")
                if self.since is not None:
                    self.waited["s"] += now - self.since
                return True
            self.holder = answer.holder
            if self.since is None:
                self.since = now
                p.log.info("waypoint_follower: %s waits for %s (held by %s)", p.robot, step.name, answer.holder)
            p.status.set("waiting", detail=f"waiting for {step.name} (held by {answer.holder})")
        stopped = now - self.since if self.since is not None else 0.0
        if stopped > p.params.passage_wait_timeout:
            raise PathError(f"waited {stopped:.0f} s for {step.name}, held by another robot")
        return False
