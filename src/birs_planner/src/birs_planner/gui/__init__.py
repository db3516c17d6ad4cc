"""The operator page: its HTTP server (gui.operator_gui, requests in gui.http_handler), the API's
contract and request parsing (gui.api), the stack behind it without ROS (gui.stack_backend),
the page's JSON of the stack's messages (gui.stack_json), the scan campaign panel
(gui.campaign_panel), storeys and lifts (gui.storey_panel), the map pictures (gui.map_pictures),
who may do what (gui.web_access). The page itself is in src/birs_planner/web/."""
