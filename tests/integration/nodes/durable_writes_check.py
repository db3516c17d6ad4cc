#!/usr/bin/env python3
"""rostest: an acknowledged write survives `kill -9` of the planner server.

Each trial starts planner_server on the same database, runs 100 concurrent writers against it
(15 mark_visited and 15 set_room_attributes writers, one per room each, and 70 register_equipment
writers, each with ids of its own), and kills the server with SIGKILL at a random moment once
the writes are being answered.
The database must then load, and hold every write whose response said success before the kill:

* an equipment id that was acknowledged is stored, at the position it was registered with;
* a room's last scan (and construction activity) is the value of its writer's last acknowledged
  call, or of the call that was in flight when the server died (it may have been committed
  without its answer arriving), never an older one.

The next trial restarts the server on that database, so each load is also a restart.
"""
import datetime
import os
import random
import signal
import subprocess
import sys
import threading
import time
import unittest

import rospy
import rostest

from birs_msgs.msg import Equipment
from geometry_msgs.msg import Point
from birs_msgs.srv import GetBuilding, MarkVisited, RegisterEquipment, SetRoomAttributes
from birs_planner import bim

TRIALS = 20
EQUIPMENT_WRITERS = 70
#: the kill lands uniformly in this window after the first acknowledged write of a trial (not
#: after the writers start: on a busy machine their first answer may take longer than that)
KILL_AFTER_FIRST_ACK_S = (0.0, 1.0)
NAMESPACE = "/durable"
FIRST_VISIT = datetime.datetime(2026, 1, 1, tzinfo=datetime.timezone.utc)
SEED = 17


class Writer(threading.Thread):
    """Sends one kind of write in sequence until stopped; ``history`` is [(value, acknowledged)]:
    True = success before the kill, False = refused, None = no answer (the server died)."""

    def __init__(self, call, values, stop):
        super().__init__(daemon=True)
        self.call, self.values, self.stop = call, values, stop
        self.history = []

    def run(self):
        for value in self.values:
            if self.stop.is_set():
                return
            try:
                acknowledged = bool(self.call(value).success)
            except (rospy.ServiceException, rospy.ROSException, OSError):
                acknowledged = None
            self.history.append((value, acknowledged))
            if acknowledged is None:
                return  # the server is gone


def allowed_values(history, initial):
    """What a sequential writer's field may hold after the kill: its last acknowledged value (or
    the initial one), or any value sent after it that got no answer."""
    last_ack = max((i for i, (_, ack) in enumerate(history) if ack), default=-1)
    allowed = {history[last_ack][0] if last_ack >= 0 else initial}
    allowed |= {v for v, ack in history[last_ack + 1:] if ack is None}
    return allowed


class DurableWrites(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("durable_writes_check")
        cls.database = os.path.join(os.environ["ROS_HOME"], "rostest_durable_writes.birs.xml")
        if os.path.exists(cls.database):
            os.unlink(cls.database)
        cls.rng = random.Random(SEED)

    def start_server(self):
        """planner_server on the database; returns the process once its services answer."""
        proc = subprocess.Popen(
            ["rosrun", "birs_planner", "planner_server", "__name:=durable_planner_server",
             f"_database:={self.database}", f"_service_namespace:={NAMESPACE}"],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if proc.poll() is not None:
                self.fail(f"planner_server exited ({proc.returncode}) on the database: {proc.stderr.read().decode()}")
            try:
                rospy.wait_for_service(NAMESPACE + "/get_building", timeout=0.5)
                if rospy.ServiceProxy(NAMESPACE + "/get_building", GetBuilding)().success:
                    self.assertEqual(bim.xml.stale_temp_files(self.database), [],
                                     "the restarted server left the killed writes' temp files")
                    return proc
            except (rospy.ROSException, rospy.ServiceException):
                pass
        proc.kill()
        self.fail("planner_server never offered its services")

    def writers(self, trial, rooms, stop):
        def service(name, srv):
            rospy.wait_for_service(NAMESPACE + "/" + name, timeout=10)
            return rospy.ServiceProxy(NAMESPACE + "/" + name, srv)

        visits, activities, equipment = {}, {}, []
        for k, room in enumerate(rooms):
            mark = service("mark_visited", MarkVisited)
            times = [bim.format_time(FIRST_VISIT + datetime.timedelta(seconds=trial * 100_000 + n * 20 + k))
                     for n in range(1000)]
            visits[room] = Writer(lambda t, room=room, mark=mark: mark(rooms=[room], time=t), times, stop)
            set_room = service("set_room_attributes", SetRoomAttributes)
            texts = [f"trial {trial} write {n}" for n in range(1000)]
            activities[room] = Writer(lambda text, room=room, s=set_room: s(room=room, construction_activity=text),
                                      texts, stop)
        for w in range(EQUIPMENT_WRITERS):
            register = service("register_equipment", RegisterEquipment)
            items = [(f"t{trial:02d}-w{w:02d}-{n:03d}", (1.0 + w * 0.5, 1.0 + n * 0.01)) for n in range(1000)]
            equipment.append(Writer(
                lambda item, r=register: r(equipment=Equipment(id=item[0], name="crash test", source="manual",
                                                               position=Point(x=item[1][0], y=item[1][1]))),
                items, stop))
        return visits, activities, equipment

    def test_acknowledged_writes_survive_kill_9(self):
        acked_equipment = {}
        total_acked = 0
        for trial in range(TRIALS):
            proc = self.start_server()
            stored = bim.read(self.database)
            rooms = [r.id for r in stored.rooms_on(stored.storey_name())]  # the sample's ground floor: 15
            initial_scan = {r.id: r.last_scan for r in stored.rooms}
            initial_activity = {r.id: r.construction_activity for r in stored.rooms}
            stop = threading.Event()
            visits, activities, equipment = self.writers(trial, rooms, stop)
            everyone = list(visits.values()) + list(activities.values()) + equipment
            self.assertEqual(len(everyone), 100)
            for writer in everyone:
                writer.start()
            deadline = time.monotonic() + 60
            while not any(ack for writer in everyone for _, ack in list(writer.history)) and time.monotonic() < deadline:
                time.sleep(0.01)
            time.sleep(self.rng.uniform(*KILL_AFTER_FIRST_ACK_S))
            os.killpg(proc.pid, signal.SIGKILL)  # rosrun's child is the node: kill the whole group
            proc.wait()
            stop.set()
            for writer in everyone:
                writer.join(timeout=30)
                self.assertFalse(writer.is_alive(), "a writer hung after the server died")

            try:
                after = bim.read(self.database)
            except bim.BuildingError as exc:
                self.fail(f"trial {trial}: the database does not load after kill -9: {exc}")
            by_id = {r.id: r for r in after.rooms}
            acked_now = 0
            for room, writer in visits.items():
                history = [(bim.parse_time(t), ack) for t, ack in writer.history]
                allowed = allowed_values(history, initial_scan[room])
                self.assertIn(by_id[room].last_scan, allowed, f"trial {trial}: {room}'s last scan lost an acknowledged "
                              f"visit; writer history tail {writer.history[-3:]}")
                acked_now += sum(1 for _, a in writer.history if a)
            for room, writer in activities.items():
                self.assertIn(by_id[room].construction_activity,
                              allowed_values(writer.history, initial_activity[room]),
                              f"trial {trial}: {room}'s activity lost an acknowledged write")
                acked_now += sum(1 for _, a in writer.history if a)
            stored_equipment = {q.id: q for q in after.equipment}
            for writer in equipment:
                for (item_id, xy), ack in writer.history:
                    if ack:
                        acked_equipment[item_id] = xy
                        acked_now += 1
                    if ack is False:
                        self.assertNotIn(item_id, stored_equipment, "a refused write was stored")
            for item_id, xy in acked_equipment.items():
                self.assertIn(item_id, stored_equipment, f"trial {trial}: acknowledged equipment {item_id} lost")
                self.assertAlmostEqual(stored_equipment[item_id].position[0], xy[0], places=6)
                self.assertAlmostEqual(stored_equipment[item_id].position[1], xy[1], places=6)
            self.assertGreater(acked_now, 0, f"trial {trial}: no write was acknowledged before the kill")
            total_acked += acked_now
            print(f"trial {trial}: {acked_now} acknowledged writes before kill -9, all in the database "
                  f"({len(after.equipment)} equipment items)", flush=True)
        print(f"{TRIALS} kill -9 trials, {total_acked} acknowledged writes, none lost", flush=True)


if __name__ == "__main__":
    rostest.rosrun("birs_tests", "durable_writes_check", DurableWrites, sys.argv)
