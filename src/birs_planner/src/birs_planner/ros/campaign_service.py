"""The planner server's plan_campaign service (birs_msgs/PlanCampaign): a scan campaign planned
on the building database (planning.campaign_plan) and the BIM grid of /semantic_map.

The grid is fetched from the map server's latched topic at the first request and kept while the
map's header stays the same; a planner server that never plans a campaign never holds it (nor
imports scipy, which the viewpoint planner needs)."""
import math
import threading

import rospy
from rospy.numpy_msg import numpy_msg

from birs_msgs.msg import SemanticMap
from birs_msgs.srv import PlanCampaign, PlanCampaignResponse

from birs_planner.common.params import dataclass_from_params
from birs_planner.planning import fleet
from birs_planner.planning.campaign import CampaignError
from birs_planner.planning.campaign_plan import DEFAULT_SPEED, plan_campaign
from birs_planner.planning.planner import PlanningError
from birs_planner.planning.viewpoints import ViewpointParams
from birs_planner.ros import convert as rc
from birs_planner.ros.convert_campaign import campaign_to_msg

DEFAULT_COVERAGE_TARGET = 0.8


def campaign_request(req, default_target=DEFAULT_COVERAGE_TARGET):
    """The Campaign fields of a PlanCampaign request or ScanCampaign goal (ValueError when bad)."""
    target = req.coverage_target or default_target
    if not 0.0 < target <= 1.0:
        raise ValueError(f"coverage_target must be in (0, 1] (0 = {default_target}), got {req.coverage_target}")
    robots = [fleet.check_robot_name(n, "robot") for n in req.robots]
    if len(set(robots)) != len(robots):
        raise ValueError(f"robots are listed twice: {', '.join(robots)}")
    return dict(storey=req.storey, rooms=[r for r in req.rooms if r.strip()],
                older_than_days=float(req.older_than_days), coverage_target=float(target),
                confirm_hazard=bool(req.confirm_hazard), return_to_start=bool(req.return_to_start), robots=robots)


class CampaignPlanService:
    def __init__(self, store, fleet_state, fleet_lock, service_name, map_topic="/semantic_map", map_timeout=10.0):
        self.store, self.fleet, self.fleet_lock = store, fleet_state, fleet_lock
        self.map_topic, self.map_timeout = map_topic, map_timeout
        self.grid, self.grid_stamp = None, None
        # ~viewpoints/<field>: where to stand in a room (ValueError for a bad value, at start-up)
        self.viewpoint_params = dataclass_from_params(
            ViewpointParams, lambda name, default: rospy.get_param("~viewpoints/" + name, default))
        self.lock = threading.Lock()  # one plan at a time: each may take seconds on a large storey
        self.service = rospy.Service(service_name, PlanCampaign, self.plan)

    def _grid(self):
        msg = rospy.wait_for_message(self.map_topic, numpy_msg(SemanticMap), timeout=self.map_timeout)
        stamp = (msg.header.stamp, msg.info.width, msg.info.height)
        if self.grid is None or stamp != self.grid_stamp:
            self.grid, self.grid_stamp = rc.semantic_map_to_gridmap(msg), stamp
        return self.grid

    def _starts(self, req, robots):
        if req.starts:
            if len(req.starts) != max(1, len(robots)):
                raise ValueError(f"starts must give one position per robot ({max(1, len(robots))}), got {len(req.starts)}")
            points = [(p.x, p.y) for p in req.starts]
            if not all(math.isfinite(v) for p in points for v in p):
                raise ValueError("starts must be finite")
            return dict(zip(robots or [""], points))
        if not robots:
            raise ValueError("starts: give where the robot is (the lone robot reports no status)")
        with self.fleet_lock:
            live = self.fleet.live(rospy.get_time())
        missing = [n for n in robots if n not in live or not live[n].has_pose]
        if missing:
            raise ValueError(f"no pose heard from robot(s) {', '.join(missing)} on robot_status: give starts")
        return {n: (live[n].x, live[n].y) for n in robots}

    def plan(self, req):
        try:
            request = campaign_request(req)
            starts = self._starts(req, request["robots"])
            with self.lock:
                grid = self._grid()
                building = self.store.snapshot()
                plan = plan_campaign(building, grid, starts, self.store.now(), request["storey"], request["rooms"],
                                     request["older_than_days"], request["coverage_target"],
                                     request["confirm_hazard"], request["return_to_start"],
                                     speed=req.speed or DEFAULT_SPEED, viewpoint_params=self.viewpoint_params)
        except rospy.ROSException as exc:
            return self._fail(f"no BIM grid on {self.map_topic}: {exc}")
        except (CampaignError, PlanningError, ValueError, KeyError) as exc:
            return self._fail(exc.args[0] if isinstance(exc, KeyError) and exc.args else str(exc))
        campaign = plan.to_campaign("planned", older_than_days=request["older_than_days"],
                                    confirm_hazard=request["confirm_hazard"],
                                    return_to_start=request["return_to_start"], robots=request["robots"])
        times = [r.time_s for r in plan.rooms] + [0.0] * len(plan.skipped)
        text = (f"{len(plan.rooms)} room(s) to scan on {plan.storey}"
                + (f", {len(plan.skipped)} skipped" if plan.skipped else "")
                + f", {len(plan.not_selected)} recent enough; about {plan.distance_m:.0f} m, {plan.time_s() / 60:.1f} min")
        rospy.loginfo("planner_server: plan_campaign: %s", text)
        return PlanCampaignResponse(success=True, message=text, campaign=campaign_to_msg(campaign, building),
                                    room_time_s=times, distance_m=plan.distance_m, duration_s=plan.time_s())

    @staticmethod
    def _fail(text):
        rospy.logwarn("planner_server: plan_campaign: %s", text)
        return PlanCampaignResponse(success=False, message=f"plan_campaign: {text}")
