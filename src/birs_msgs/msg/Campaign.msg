# A scan campaign as the building database keeps it (birs_planner.model.campaign.Campaign).
string id
string storey
string state                     # running, succeeded, cancelled, aborted
string message
float64 older_than_days
float64 coverage_target
bool confirm_hazard
bool return_to_start
float64 max_duration             # s; 0 = no limit
string[] robots                  # the fleet's robots it was split among; empty = the only robot
string started                   # ISO 8601 UTC
string ended
string report                    # the directory of its report
birs_msgs/CampaignRoom[] rooms   # each robot's in visiting order
