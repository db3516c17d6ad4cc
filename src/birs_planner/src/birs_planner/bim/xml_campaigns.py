"""Scan campaigns in the BIRS XML database (<campaigns>, birs.xsd's campaignType)."""
from lxml import etree

from birs_planner.model.campaign import Campaign, CampaignRoom
from birs_planner.model.elements import format_time, parse_time


def _opt_float(text):
    return None if text in (None, "") else float(text)


def _opt_time(text):
    return parse_time(text) if text else None


def _optional(**values):
    return {k: repr(float(v)) for k, v in values.items() if v is not None}


def campaigns_to_xml(root, campaigns):
    """Append <campaigns> to the database's ``root`` (nothing without campaigns)."""
    if not campaigns:
        return
    parent = etree.SubElement(root, "campaigns")
    for c in campaigns:
        e = etree.SubElement(parent, "campaign", id=c.id, storey=c.storey, state=c.state,
                             older_than_days=repr(float(c.older_than_days)),
                             coverage_target=repr(float(c.coverage_target)),
                             confirm_hazard=str(bool(c.confirm_hazard)).lower(),
                             return_to_start=str(bool(c.return_to_start)).lower(),
                             max_duration=repr(float(c.max_duration)),
                             started=format_time(c.started), ended=format_time(c.ended))
        if c.robots:
            e.set("robots", " ".join(c.robots))
        if c.report:
            e.set("report", c.report)
        if c.message:
            etree.SubElement(e, "message").text = c.message
        for r in c.rooms:
            x = etree.SubElement(e, "room", room_id=r.room_id, outcome=r.outcome,
                                 viewpoints_driven=str(int(r.viewpoints_driven)),
                                 distance_m=repr(float(r.distance_m)), started=format_time(r.started),
                                 ended=format_time(r.ended),
                                 **_optional(predicted=r.predicted, coverage_before=r.coverage_before,
                                             coverage_after=r.coverage_after))
            if r.robot:
                x.set("robot", r.robot)
            if r.reason:
                etree.SubElement(x, "reason").text = r.reason
            if r.viewpoints:
                etree.SubElement(x, "viewpoints").text = " ".join(repr(float(v)) for p in r.viewpoints for v in p)


def campaigns_from_xml(root):
    """The campaigns of a validated database's ``root``."""
    parent = root.find("campaigns")
    out = []
    for e in parent if parent is not None else ():
        rooms = []
        for x in e.findall("room"):
            values = [float(v) for v in (x.findtext("viewpoints") or "").split()]
            rooms.append(CampaignRoom(
                room_id=x.get("room_id"), robot=x.get("robot", ""), outcome=x.get("outcome"),
                reason=x.findtext("reason") or "", viewpoints=list(zip(values[0::2], values[1::2])),
                predicted=_opt_float(x.get("predicted")), viewpoints_driven=int(x.get("viewpoints_driven")),
                coverage_before=_opt_float(x.get("coverage_before")),
                coverage_after=_opt_float(x.get("coverage_after")), distance_m=float(x.get("distance_m")),
                started=_opt_time(x.get("started")), ended=_opt_time(x.get("ended"))))
        out.append(Campaign(
            id=e.get("id"), storey=e.get("storey"), state=e.get("state"), message=e.findtext("message") or "",
            older_than_days=float(e.get("older_than_days")), coverage_target=float(e.get("coverage_target")),
            confirm_hazard=e.get("confirm_hazard") in ("true", "1"),
            return_to_start=e.get("return_to_start") in ("true", "1"), max_duration=float(e.get("max_duration")),
            robots=(e.get("robots") or "").split(), started=_opt_time(e.get("started")),
            ended=_opt_time(e.get("ended")), report=e.get("report", ""), rooms=rooms))
    return out
