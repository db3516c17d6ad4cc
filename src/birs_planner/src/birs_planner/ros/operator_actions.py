"""The operator page's ROS wiring beside its node (nodes/operator_gui): how an action goal's end
reads on the page (DONE_STATES), and the scan campaign panel's ROS side: the planner server's
plan_campaign for the preview, the ScanCampaign action client for start, progress and cancel.
What the panel accepts, keeps and shows is birs_planner.gui.campaign_panel's."""
import actionlib
import rospy
from actionlib_msgs.msg import GoalStatus, GoalStatusArray
from geometry_msgs.msg import Point

from birs_msgs.msg import ScanCampaignAction, ScanCampaignGoal
from birs_msgs.srv import PlanCampaign
from birs_planner.gui import campaign_panel
from birs_planner.gui.api import BackendUnavailable, RequestError
from birs_planner.ros.convert_campaign import campaign_from_msg

DONE_STATES = {GoalStatus.SUCCEEDED: "succeeded", GoalStatus.ABORTED: "aborted", GoalStatus.REJECTED: "rejected",
               GoalStatus.PREEMPTED: "cancelled", GoalStatus.RECALLED: "cancelled", GoalStatus.LOST: "lost"}


def room_labels(campaign_msg):
    """{room id: label} of a birs_msgs/Campaign (the model Campaign keeps ids only)."""
    return {r.room_id: r.room for r in campaign_msg.rooms}


def plan_preview(call, request, robots, starts):
    """The page's preview (campaign_panel.preview_json) of plan_campaign's answer to ``request``
    (a campaign_panel.CampaignRequest); ``call(service, srv_class, **fields)`` is the node's
    service call (BackendUnavailable when the planner server is down). RequestError with the
    planner's message when it refuses."""
    r = call("plan_campaign", PlanCampaign, storey=request.storey, rooms=list(request.rooms),
             older_than_days=request.older_than_days, coverage_target=request.coverage_target,
             confirm_hazard=request.confirm_hazard, return_to_start=request.return_to_start, robots=list(robots),
             starts=[Point(x, y, 0.0) for x, y in starts], speed=0.0)
    if not r.success:
        raise RequestError(r.message)
    try:
        campaign = campaign_from_msg(r.campaign)
    except ValueError as exc:
        raise BackendUnavailable(f"plan_campaign answered a campaign the page cannot read: {exc}") from None
    return campaign_panel.preview_json(campaign, room_labels(r.campaign), list(r.room_time_s), r.distance_m,
                                       r.duration_s, r.message)


def result_to_json(result):
    """(campaign_panel.result_json of a ScanCampaign result or None, and a note when its campaign
    could not be read)."""
    if result is None:
        return None, ""
    campaign, note = None, ""
    if result.campaign.id:  # "" when the server refused the goal before planning
        try:
            campaign = campaign_from_msg(result.campaign)
        except ValueError as exc:
            note = f" (its rooms cannot be shown: {exc})"
    return campaign_panel.result_json(result, campaign, room_labels(result.campaign)), note


class CampaignClient(campaign_panel.CampaignProgress):
    """The page's ScanCampaign action client (``action``: /birs/scan_campaign); the progress is
    CampaignProgress's."""

    def __init__(self, action):
        super().__init__(action)
        self.client = actionlib.SimpleActionClient(action, ScanCampaignAction)
        rospy.Subscriber(action + "/status", GoalStatusArray, self.on_status, queue_size=1)

    def send_goal(self, seq, request, robots):
        goal = ScanCampaignGoal(storey=request.storey, rooms=list(request.rooms),
                                older_than_days=request.older_than_days, coverage_target=request.coverage_target,
                                confirm_hazard=request.confirm_hazard, max_duration=request.max_duration,
                                return_to_start=request.return_to_start, robots=robots)
        self.client.send_goal(goal, done_cb=lambda state, result: self.on_done(seq, state, result),
                              feedback_cb=lambda fb: self.on_feedback(seq, campaign_panel.feedback_json(fb)))

    def on_done(self, seq, state, result):
        message = (result.message if result is not None else "") or self.client.get_goal_status_text()
        shown, note = result_to_json(result)
        if self.finish(seq, DONE_STATES.get(state, "done"), message + note, shown):
            rospy.loginfo("operator_gui: scan campaign %s %s: %s", self.snapshot()["campaign_id"] or "(not started)",
                          DONE_STATES.get(state, "done"), message + note)

    def cancel_goal(self):
        self.client.cancel_goal()
