"""Driving the planned route: A* on the costmap (navigation.astar), pure pursuit
(navigation.follower), giving way to another robot (navigation.give_way)."""
