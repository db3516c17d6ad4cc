"""The operator page: its HTTP server and access control; the page itself is in src/birs_planner/web/."""
