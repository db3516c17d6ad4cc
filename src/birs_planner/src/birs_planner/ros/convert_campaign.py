"""Scan campaigns between the model (model.campaign) and birs_msgs/Campaign, CampaignRoom.

Imports message classes only, never rospy (as ros.convert)."""
import math

from geometry_msgs.msg import Point

from birs_msgs.msg import Campaign as CampaignMsg
from birs_msgs.msg import CampaignRoom as CampaignRoomMsg

from birs_planner import bim
from birs_planner.model.campaign import CAMPAIGN_STATES, ROOM_OUTCOMES, Campaign, CampaignRoom
from birs_planner.planning import fleet
from birs_planner.ros.convert import _measured, _opt_time_text, _or_unmeasured


def campaign_to_msg(campaign, building=None):
    """birs_msgs/Campaign; ``building`` gives the rooms' labels."""
    labels = {r.id: r.label for r in building.rooms} if building is not None else {}
    return CampaignMsg(
        id=campaign.id, storey=campaign.storey, state=campaign.state, message=campaign.message,
        older_than_days=campaign.older_than_days, coverage_target=campaign.coverage_target,
        confirm_hazard=campaign.confirm_hazard, return_to_start=campaign.return_to_start,
        max_duration=campaign.max_duration, robots=list(campaign.robots), started=bim.format_time(campaign.started),
        ended=bim.format_time(campaign.ended), report=campaign.report,
        rooms=[CampaignRoomMsg(
            room_id=r.room_id, room=labels.get(r.room_id, r.room_id), robot=r.robot, outcome=r.outcome,
            reason=r.reason, viewpoints=[Point(x, y, 0.0) for x, y in r.viewpoints],
            predicted=_or_unmeasured(r.predicted), viewpoints_driven=r.viewpoints_driven,
            coverage_before=_or_unmeasured(r.coverage_before), coverage_after=_or_unmeasured(r.coverage_after),
            distance_m=r.distance_m, started=bim.format_time(r.started), ended=bim.format_time(r.ended))
            for r in campaign.rooms])


def _fraction(value, what):
    v = _measured(value)
    if v is not None and v > 1.0:
        raise ValueError(f"{what} must be a fraction in [0, 1] or -1 (not measured), got {value}")
    return v


def campaign_from_msg(msg):
    """model Campaign from a birs_msgs/Campaign; ValueError (naming the field) for a bad one."""
    if not msg.id.strip() or any(c.isspace() for c in msg.id):
        raise ValueError(f"campaign id {msg.id!r} must be a non-empty word")
    if msg.state not in CAMPAIGN_STATES:
        raise ValueError(f"campaign state {msg.state!r} is not one of {', '.join(CAMPAIGN_STATES)}")
    for name in ("older_than_days", "max_duration"):
        if not (getattr(msg, name) >= 0 and math.isfinite(getattr(msg, name))):
            raise ValueError(f"campaign {name} must be finite and >= 0, got {getattr(msg, name)}")
    if not 0.0 < msg.coverage_target <= 1.0:
        raise ValueError(f"campaign coverage_target must be in (0, 1], got {msg.coverage_target}")
    rooms = []
    for r in msg.rooms:
        if r.outcome not in ROOM_OUTCOMES:
            raise ValueError(f"campaign room {r.room_id!r}: outcome {r.outcome!r} is not one of "
                             f"{', '.join(ROOM_OUTCOMES)}")
        if not (r.distance_m >= 0 and math.isfinite(r.distance_m)):
            raise ValueError(f"campaign room {r.room_id!r}: distance_m must be finite and >= 0")
        if not all(math.isfinite(p.x) and math.isfinite(p.y) for p in r.viewpoints):
            raise ValueError(f"campaign room {r.room_id!r}: viewpoints must be finite")
        rooms.append(CampaignRoom(
            room_id=r.room_id, robot=fleet.check_robot_name(r.robot, "campaign room robot", empty_ok=True),
            outcome=r.outcome, reason=r.reason, viewpoints=[(p.x, p.y) for p in r.viewpoints],
            predicted=_fraction(r.predicted, "predicted"), viewpoints_driven=int(r.viewpoints_driven),
            coverage_before=_fraction(r.coverage_before, "coverage_before"),
            coverage_after=_fraction(r.coverage_after, "coverage_after"), distance_m=r.distance_m,
            started=_opt_time_text(r.started, "started"), ended=_opt_time_text(r.ended, "ended")))
    return Campaign(
        id=msg.id, storey=msg.storey, state=msg.state, message=msg.message, older_than_days=msg.older_than_days,
        coverage_target=msg.coverage_target, confirm_hazard=msg.confirm_hazard,
        return_to_start=msg.return_to_start, max_duration=msg.max_duration,
        robots=[fleet.check_robot_name(n, "campaign robot") for n in msg.robots],
        started=_opt_time_text(msg.started, "started"), ended=_opt_time_text(msg.ended, "ended"),
        report=msg.report, rooms=rooms)
