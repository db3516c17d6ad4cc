"""Driving a scan campaign (model.campaign.Campaign, planned by planning.campaign_plan), room by
room, with what the stack measures; the campaign server wires the hooks to ROS.

For each room still to come of a robot's tour:

1. its coverage before is the merger's measured coverage now; a room the lidar has already seen
   enough of (on the way to another) is done without a detour;
2. the robot drives there along the semantic route (``hooks.navigate``); a route that is
   refused or fails skips the room with its reason: a high-hazard route not confirmed
   (``skipped: hazard``), no route (``skipped: unreachable``), or a route the robot found
   blocked on the way, a door closed or an obstacle the BIM does not have (``skipped: closed
   off``). A navigation interrupted by a restarted follower is sent again (``RETRIES``);
3. it drives the room's viewpoints in turn and stops as soon as the measured coverage reaches
   the target: ``done``; with the viewpoints exhausted, ``target not reached`` and why.

The campaign is saved (``hooks.save``) when a turn starts and when it ends, so a restart resumes
with the rooms still pending, and an interrupted turn starts again at its next viewpoint.
Cancelling (``hooks.cancelled()``) stops between two drives (the drive itself is preempted by
the hooks) and marks the rest ``cancelled``; past ``max_duration`` the rest are ``timed out``.
A campaign the stack stopped during (not a restarted node of the same launch) is ended by
``interrupt`` when the next stack starts: a robot never drives off on its own at start-up.
"""
from dataclasses import dataclass
import threading

from birs_planner.model.campaign import (ACTIVE, CANCELLED, DONE, NOT_REACHED, SKIPPED_CLOSED, SKIPPED_HAZARD,
                                         SKIPPED_UNREACHABLE, TIMED_OUT)

#: A navigation interrupted by a follower restart is sent again this many times.
RETRIES = 2
#: What hooks.navigate reports besides success: the room's outcome for each.
HAZARD, UNREACHABLE, BLOCKED, RESTARTED, PREEMPTED = "hazard", "unreachable", "blocked", "restarted", "preempted"
SKIP_OUTCOME = {HAZARD: SKIPPED_HAZARD, UNREACHABLE: SKIPPED_UNREACHABLE, BLOCKED: SKIPPED_CLOSED}


@dataclass
class Drive:
    """What one drive did: ``failure`` "" when it arrived, else HAZARD, UNREACHABLE, BLOCKED,
    RESTARTED or PREEMPTED; ``text`` says why; ``distance_m`` driven."""

    failure: str = ""
    text: str = ""
    distance_m: float = 0.0


class CampaignRunner:
    """Runs ``campaign``'s remaining rooms, one thread per robot of its tours.

    ``hooks``: navigate(robot, room_id, confirm_hazard) -> Drive; drive_to(robot, x, y) -> Drive;
    coverage(room_id) -> measured share (0-1) or None; save(campaign); progress(campaign, robot,
    room, coverage); scanned(robot, room_id): the room's scan date is now; return_to_start(robot);
    now() -> the stack's date (datetime); elapsed() -> s since the campaign began (for
    max_duration); cancelled() -> bool."""

    def __init__(self, campaign, hooks):
        self.campaign, self.hooks = campaign, hooks
        self.lock = threading.RLock()  # the robots' threads share the campaign and its saves

    def run(self):
        """Drive every robot's remaining rooms (in parallel), then end the campaign; returns it."""
        robots = sorted({r.robot for r in self.campaign.remaining()})
        errors = []

        def tour(robot):
            try:
                self.run_tour(robot)
            except BaseException as exc:  # re-raised below, as the first robot's would be
                errors.append(exc)
        threads = [threading.Thread(target=tour, args=(robot,), daemon=True) for robot in robots[1:]]
        for t in threads:
            t.start()
        try:
            if robots:
                self.run_tour(robots[0])
        finally:  # no robot drives on after run() has returned or raised
            for t in threads:
                t.join()
        if errors:  # not ended: the campaign stays running, to be resumed
            raise errors[0]
        return self.finish()

    def finish(self):
        c, hooks = self.campaign, self.hooks
        with self.lock:
            counts = c.counts()
            if counts.get(CANCELLED):
                c.state = "cancelled"
            elif counts.get(TIMED_OUT):
                c.state = "aborted"
            else:
                c.state = "succeeded"
            c.ended = hooks.now()
            c.message = summary(c)
            hooks.save(c)
        return c

    def _out_of_time(self):
        limit = self.campaign.max_duration
        return limit > 0 and self.hooks.elapsed() >= limit

    def _end(self, room, outcome, reason):
        with self.lock:
            room.outcome, room.reason, room.ended = outcome, reason, self.hooks.now()
            room.coverage_after = self.hooks.coverage(room.room_id)
            if outcome in (DONE, NOT_REACHED):
                # the room was scanned now, even when seen from another (through glass, a door)
                self.hooks.scanned(room.robot, room.room_id)
            self.hooks.save(self.campaign)

    def run_tour(self, robot):
        c, hooks = self.campaign, self.hooks
        for room in c.remaining(robot):
            if hooks.cancelled():
                self._end(room, CANCELLED, "the campaign was cancelled before this room")
                continue
            if self._out_of_time():
                self._end(room, TIMED_OUT, f"max_duration {c.max_duration:.0f} s reached before this room")
                continue
            self.scan_room(robot, room)
        if c.return_to_start and not hooks.cancelled() and c.rooms:
            hooks.return_to_start(robot)

    def scan_room(self, robot, room):
        c, hooks = self.campaign, self.hooks
        with self.lock:
            resumed = room.outcome == ACTIVE
            if not resumed:
                room.started = hooks.now()
                room.coverage_before = hooks.coverage(room.room_id)
            room.outcome = ACTIVE
            hooks.save(c)
        hooks.progress(c, robot, room, room.coverage_before)
        if _reached(room.coverage_before, c.coverage_target):
            return self._end(room, DONE, f"already {room.coverage_before:.0%} seen before the turn")
        drive = Drive(failure=RESTARTED)
        for _attempt in range(RETRIES + 1):
            drive = hooks.navigate(robot, room.room_id, c.confirm_hazard)
            room.distance_m += drive.distance_m
            if drive.failure != RESTARTED or hooks.cancelled():
                break
        if drive.failure == PREEMPTED or (drive.failure and hooks.cancelled()):
            return self._end(room, CANCELLED, "cancelled on the way to the room")
        if drive.failure:
            return self._end(room, SKIP_OUTCOME.get(drive.failure, SKIPPED_UNREACHABLE), drive.text)
        failures = []
        while room.viewpoints_driven < len(room.viewpoints):
            seen = hooks.coverage(room.room_id)
            hooks.progress(c, robot, room, seen)
            if _reached(seen, c.coverage_target):
                break
            if hooks.cancelled():
                return self._end(room, CANCELLED, f"cancelled after {room.viewpoints_driven} viewpoint(s)")
            if self._out_of_time():
                return self._end(room, TIMED_OUT, f"max_duration {c.max_duration:.0f} s reached in the room")
            x, y = room.viewpoints[room.viewpoints_driven]
            step = hooks.drive_to(robot, x, y)
            room.distance_m += step.distance_m
            if step.failure == PREEMPTED:
                return self._end(room, CANCELLED, f"cancelled after {room.viewpoints_driven} viewpoint(s)")
            if step.failure:
                failures.append(f"viewpoint {room.viewpoints_driven + 1} ({x:.1f}, {y:.1f}): {step.text}")
            with self.lock:
                room.viewpoints_driven += 1
                hooks.save(c)
        seen = hooks.coverage(room.room_id)
        if _reached(seen, c.coverage_target):
            where = f"from {room.viewpoints_driven} viewpoint(s)" if room.viewpoints_driven else "on arrival"
            return self._end(room, DONE, f"{seen:.0%} seen {where}")
        return self._end(room, NOT_REACHED, not_reached_reason(room, seen, c.coverage_target, failures))


def interrupt(campaign, now, reason):
    """End a campaign no server is running any more (the stack stopped during it): its rooms still
    to come are cancelled with ``reason`` and the campaign "aborted", so a stack started later
    does not drive off on its own. Returns the campaign."""
    for room in campaign.remaining():
        room.outcome, room.reason, room.ended = CANCELLED, reason, now
    campaign.state, campaign.ended = "aborted", now
    campaign.message = f"campaign aborted ({reason}): " + summary(campaign).split(": ", 1)[1]
    return campaign


def _reached(coverage, target):
    return coverage is not None and coverage >= target - 1e-9


def not_reached_reason(room, seen, target, failures):
    """Why a room's measured coverage stayed under the target after its viewpoints."""
    measured = "coverage not measured (is the merger running?)" if seen is None else f"{seen:.0%} seen"
    parts = [f"{measured} < {target:.0%} after {room.viewpoints_driven} viewpoint(s)"]
    if failures:
        parts.append("not reached: " + "; ".join(failures) + " (a closed door or an obstacle not in the BIM)")
    elif room.predicted is not None and room.predicted < target:
        parts.append(f"the BIM predicts {room.predicted:.0%} at most (walls or furniture hide the rest)")
    else:
        parts.append(f"the BIM predicts {room.predicted or 0:.0%}: furniture or obstacles not in the BIM hide the rest")
    return "; ".join(parts)


def summary(campaign):
    """One line: how the campaign ended."""
    counts = campaign.counts()
    skipped = sum(v for k, v in counts.items() if k.startswith("skipped"))
    parts = [f"{counts.get(DONE, 0)} of {len(campaign.rooms)} room(s) done"]
    for label, n in (("target not reached", counts.get(NOT_REACHED, 0)), ("skipped", skipped),
                     ("timed out", counts.get(TIMED_OUT, 0)), ("cancelled", counts.get(CANCELLED, 0))):
        if n:
            parts.append(f"{n} {label}")
    return f"campaign {campaign.state}: " + ", ".join(parts) + f", {campaign.distance_m:.1f} m driven"
