#!/usr/bin/env python3
"""A busy machine for rostests: a busy-loop process pinned to CPU 0 for as long as this node runs.

Sets ~pid (the busy process's) so a test can check that it really burns a core.
"""
import os
import signal
import subprocess
import sys

import rospy

BUSY = "import os\ntry:\n    os.sched_setaffinity(0, {0})\nexcept OSError:\n    pass\nwhile True:\n    pass\n"


def main():
    rospy.init_node("cpu_hog")
    hog = subprocess.Popen([sys.executable, "-c", BUSY])
    rospy.set_param("~pid", hog.pid)
    rospy.loginfo("cpu_hog: pid %d busy on CPU 0", hog.pid)
    rospy.on_shutdown(lambda: hog.send_signal(signal.SIGKILL))
    try:
        rospy.spin()
    finally:
        hog.kill()


if __name__ == "__main__":
    main()
