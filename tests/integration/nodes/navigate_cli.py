"""Goals from processes of their own, as a shell loop sends them: the `birs_navigate` CLI."""
import json
import os
import subprocess
import sys

import rospkg

SCRIPT = os.path.join(rospkg.RosPack().get_path("birs_planner"), "scripts", "birs_navigate")


def navigate_in_new_process(room, timeout=300.0, action="navigate_to_room"):
    """Run ``birs_navigate ROOM --json`` (what ``rosrun birs_planner birs_navigate`` runs); its
    outcome {"state", "text", "message", ...} and exit code."""
    proc = subprocess.run([sys.executable, SCRIPT, room, "--confirm-hazard", "--json", "--action", action,
                           "--timeout", str(timeout)], capture_output=True, text=True, timeout=timeout + 120)
    lines = proc.stdout.strip().splitlines()
    if not lines:
        raise AssertionError(f"birs_navigate {room} exited {proc.returncode} without an outcome: {proc.stderr[-2000:]}")
    return json.loads(lines[-1]), proc.returncode
