# The robot was in a room from `entered` to `exited` (ISO 8601 UTC; exited empty = still there).
string room_id
string entered
string exited
