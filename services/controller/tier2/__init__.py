"""SemaFORR's deliberative tier 2 over what the robot has perceived: an occupancy grid from
its own scans, planners that vote on a route, waypoints with landmarks, and following."""
