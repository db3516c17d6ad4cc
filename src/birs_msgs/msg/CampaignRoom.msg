# One room's turn in a scan campaign (birs_planner.model.campaign.CampaignRoom).
string room_id                   # IFC GlobalId
string room                      # its label (LongName or Name)
string robot                     # the robot whose tour has it; empty = the only robot
string outcome                   # pending, active, done, target not reached, skipped: hazard,
                                 # skipped: unreachable, skipped: closed off, timed out, cancelled
string reason                    # why it was selected, then why it ended so
geometry_msgs/Point[] viewpoints # where to stand, in visiting order (map frame)
float64 predicted                # share of its floor the plan expects the lidar to see; -1 = not planned
uint32 viewpoints_driven
float64 coverage_before          # the merger's measured coverage (0-1) when the turn began; -1 = not measured
float64 coverage_after           # ... when it ended
float64 distance_m               # driven during the turn
string started                   # ISO 8601 UTC
string ended
