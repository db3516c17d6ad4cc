#!/usr/bin/env python3
"""rostest: the operator GUI driven in headless Chromium against the running stack.

See the one storey of the sample building (selected, the map drawn, the robot's room looked up
on it), choose a room and see its attributes, plan, raise a weight and see the route change, have
bad weights refused by the page and the server, meet the hazard confirmation (it blocks until
Confirm), press Move Robot and see the pose move, Cancel and see it stop; last, preview, start and
cancel a scan campaign (the campaign server of planner.launch); then the sample's two storeys: the
lift drawn, a lift request's banner and its confirmation answered by the waypoint follower, the
robot carried upstairs from the page (a refused spot first) and the view following it. Access control:
a second GUI bound to 0.0.0.0 answers 401 without its token and works after the ?token= link, and
a page served from another origin cannot make either GUI send a goal (403; no goal message, the
robot does not move). Screenshots go to out/gui/*.png in the repository.
"""
import http.server
import threading
import json
import math
import os
import sys
import time
import unittest
import urllib.error
import urllib.request

import rospy
import rostest
from birs_msgs.msg import LiftRequest, NavigateToRoomActionGoal
from geometry_msgs.msg import Point
from selenium import webdriver
from selenium.common.exceptions import ElementClickInterceptedException, StaleElementReferenceException
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import Select, WebDriverWait

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
OUT = os.path.join(ROOT, "out", "gui")
CHROMIUM, CHROMEDRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"


class OperatorGuiBrowser(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("operator_gui_browser_check")
        deadline = time.monotonic() + 120
        while not rospy.has_param("/operator_gui/url"):  # set once the node listens
            if time.monotonic() > deadline:
                raise RuntimeError("operator_gui never set /operator_gui/url")
            time.sleep(0.5)
        cls.url = rospy.get_param("/operator_gui/url")
        cls.wait_stack_ready()
        os.makedirs(OUT, exist_ok=True)
        options = webdriver.ChromeOptions()
        options.binary_location = CHROMIUM
        for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                    "--window-size=1280,1000"):
            options.add_argument(arg)
        options.set_capability("goog:loggingPrefs", {"performance": "ALL"})  # HTTP statuses the page got
        cls.goals_sent = []
        rospy.Subscriber("navigate_to_room/goal", NavigateToRoomActionGoal, cls.goals_sent.append)
        cls.driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
        cls.driver.get(cls.url)

    @classmethod
    def tearDownClass(cls):
        cls.driver.quit()

    @classmethod
    def api(cls, method, path, body=None, base=None, headers=None):
        data = json.dumps(body).encode() if body is not None else None
        req = urllib.request.Request((base or cls.url).rstrip("/") + path, data=data, method=method,
                                     headers={"Content-Type": "application/json", **(headers or {})})
        try:
            with urllib.request.urlopen(req, timeout=10) as resp:
                return resp.status, json.loads(resp.read())
        except urllib.error.HTTPError as err:
            return err.code, json.loads(err.read())

    @classmethod
    def wait_stack_ready(cls, timeout=120):
        deadline = time.monotonic() + timeout
        status = None
        while time.monotonic() < deadline:
            try:
                code, status = cls.api("GET", "/api/status")
                if code == 200 and status["stack"]["ok"] and status["pose"] and cls.api("GET", "/api/building")[0] == 200:
                    return
            except (OSError, ValueError):
                pass
            time.sleep(0.5)
        raise RuntimeError(f"stack not ready after {timeout} s: last status {status}")

    # -- page helpers ---------------------------------------------------------------------------------
    def el(self, element_id):
        return self.driver.find_element(By.ID, element_id)

    def text(self, element_id):
        return self.el(element_id).text

    def wait(self, condition, timeout=20, what=""):
        # the page rebuilds some elements (e.g. the weights form on Reload) while we look
        return WebDriverWait(self.driver, timeout, ignored_exceptions=[StaleElementReferenceException]).until(
            lambda _d: condition(), what)

    def wait_text(self, element_id, expected, timeout=20):
        self.wait(lambda: expected in self.text(element_id), timeout,
                  f"#{element_id} never showed {expected!r} (shows {self.text(element_id)!r})")

    def shot(self, name):
        path = os.path.join(OUT, name)
        self.assertTrue(self.driver.save_screenshot(path), path)

    def choose(self, query, option_text):
        search = self.el("room-search")
        search.clear()
        search.send_keys(query)
        options = [o.text for o in Select(self.el("destination")).options]
        self.assertIn(option_text, options)
        Select(self.el("destination")).select_by_visible_text(option_text)
        self.wait_text("attr-name", option_text)
        return options

    def set_weight(self, name, value):
        field = self.el(f"weight-{name}")
        self.driver.execute_script("arguments[0].scrollIntoView({block: 'center'})", field)
        field.clear()
        field.send_keys(value)
        self.assertEqual(field.get_attribute("value"), value)
        return field

    def tearDown(self):
        if not getattr(self._outcome, "success", True):  # what the page showed when it failed
            self.driver.save_screenshot(os.path.join(OUT, f"failed_{self._testMethodName}.png"))

    def page_pose(self):
        pose = self.el("pose")
        x, y = pose.get_attribute("data-x"), pose.get_attribute("data-y")
        return (float(x), float(y)) if x is not None and y is not None else None

    def nav_state(self):
        return self.el("nav-state").get_attribute("data-state")

    def save_weights_and_wait(self):
        self.el("save-weights").click()
        self.wait_text("message", "weights saved")

    def plan_and_wait(self, button, expected_room):
        before = self.text("route-message")
        self.el(button).click()
        self.wait(lambda: self.text("route-message") != before and expected_room in self.text("route-text"), 20,
                  f"route never went through {expected_room} (route: {self.text('route-text')!r})")

    # -- tests ----------------------------------------------------------------------------------------
    def test_1_page_shows_building_and_robot(self):
        self.wait(lambda: len(Select(self.el("destination")).options) == 15, 30, "the 15 rooms never appeared")
        self.wait(lambda: self.page_pose() is not None, 30, "the robot pose never appeared")
        self.wait(lambda: self.driver.find_elements(By.ID, "map-image"), 30, "the BIM map never appeared")
        x, y = self.page_pose()
        self.assertLess(math.hypot(x - 2.0, y - 15.0), 0.5, "the robot starts at (2, 15)")
        self.assertEqual(self.text("robot-room"), "CORRIDOR OUEST")
        self.assertEqual(len(self.driver.find_elements(By.CSS_SELECTOR, "#rooms-layer .room")), 15)
        self.assertEqual(len(self.driver.find_elements(By.CSS_SELECTOR, ".hazard-overlay")), 1, "one high hazard: S1")
        labels = [t.text for t in self.driver.find_elements(By.CSS_SELECTOR, "#labels-layer text")]
        self.assertIn("⚠ S1", labels)
        self.assertTrue(self.driver.find_elements(By.ID, "robot-marker"))
        self.assertEqual(self.text("stack-state"), "stack running")
        building = self.api("GET", "/api/building")[1]
        self.assertEqual((building["storeys"], building["active_storey"]), (["Niveau 0", "Niveau 1"], "Niveau 0"))
        self.assertEqual({r["storey"] for r in building["rooms"]}, {"Niveau 0", "Niveau 1"})
        self.assertEqual(building["passages"], [], "the sample's rooms are joined by doors only")
        storey = Select(self.el("storey"))
        self.assertEqual([o.get_attribute("value") for o in storey.options], ["Niveau 0", "Niveau 1"])
        self.assertEqual(storey.first_selected_option.get_attribute("value"), "Niveau 0")
        self.assertFalse(self.el("storey-note").is_displayed(), "the robot's storey: the grid shows")
        self.assertEqual(len(self.driver.find_elements(By.CSS_SELECTOR, "#links-layer .door-mark")),
                         len([d for d in building["doors"] if d["storey"] == "Niveau 0"]), "the storey's doors")
        self.assertEqual(self.el("weight-w_opening").get_attribute("value"), "2")
        self.shot("01_page.png")

    def test_2_choose_room_and_see_attributes(self):
        options = self.choose("corridor est", "CORRIDOR EST (E)")
        self.assertEqual(options, ["CORRIDOR EST (E)"], "the search filters the rooms")
        self.assertEqual(self.text("attr-area"), "240 m²")
        self.assertIn("Concrete", self.text("attr-walls"))
        self.assertIn("2026-11-21 (10 days ago)", self.text("attr-last-scan"))
        self.assertEqual(self.text("attr-coverage"), "not measured", "no mission yet")
        self.assertEqual(self.text("attr-hazard"), "none")
        self.assertEqual(self.text("attr-activity"), "none")
        self.shot("02_room_attributes.png")
        self.choose("sud 1", "CORRIDOR SUD 1 (S1)")
        self.assertEqual(self.text("attr-hazard"), "high")
        self.assertEqual(self.text("attr-activity"), "Concrete slab pouring")
        self.assertIn("2026-10-15", self.text("attr-last-scan"))
        rooms = {p.get_attribute("data-room-id"): p.get_attribute("class")
                 for p in self.driver.find_elements(By.CSS_SELECTOR, "#rooms-layer .room")}
        building = self.api("GET", "/api/building")[1]
        by_name = {r["name"]: r["id"] for r in building["rooms"]}
        self.assertIn("scan-old", rooms[by_name["S1"]], "47 days since the last scan: needs scanning")
        self.assertIn("scan-old", rooms[by_name["S2"]], "never scanned: needs scanning")
        self.assertIn("scan-recent", rooms[by_name["W"]], "scanned 3 days ago")
        self.assertIn("scan-medium", rooms[by_name["E"]], "scanned 10 days ago")
        self.assertIn("selected", rooms[by_name["S1"]])

    def test_3_plan_shows_route_and_weight(self):
        self.choose("corridor est", "CORRIDOR EST (E)")
        self.plan_and_wait("plan", "CORRIDOR NORD")
        self.assertEqual(self.text("route-text"),
                         "CORRIDOR OUEST → D04 → CORRIDOR NORD → D05 → CORRIDOR EST")
        self.assertEqual(self.text("total-weight"), "82")
        self.assertFalse(self.el("route-warning").is_displayed())
        self.assertIn("avoid high-hazard room(s) CORRIDOR SUD 1", self.text("route-message"))
        points = self.el("route-line").get_attribute("points").split()
        self.assertEqual(len(points), 5)
        self.assertEqual(len(self.driver.find_elements(By.CSS_SELECTOR, "#route-layer .waypoint")), 5)
        self.shot("03_route.png")
        code, route = self.api("POST", "/api/plan", {"goal": "E"})
        self.assertEqual((code, route["storey"]), (200, "Niveau 0"), route)
        self.assertEqual([s["kind"] for s in route["semantic_path"]], ["room", "door", "room", "door", "room"])

    def test_4_raised_weight_changes_the_route(self):
        self.choose("corridor est", "CORRIDOR EST (E)")
        self.set_weight("material_curtain_wall", "200")
        self.save_weights_and_wait()
        self.assertEqual(self.api("GET", "/api/weights")[1]["weights"]["material_curtain_wall"], 200.0,
                         "Save persisted the weight through set_weights")
        try:
            self.plan_and_wait("replan", "ENTREPOT 1")
            self.assertNotIn("CORRIDOR NORD", self.text("route-text"))
            self.assertEqual(self.text("total-weight"), "98")
            self.shot("04_weight_changed_route.png")
        finally:
            self.set_weight("material_curtain_wall", "12")
            self.save_weights_and_wait()
        self.plan_and_wait("replan", "CORRIDOR NORD")
        self.assertEqual(self.text("total-weight"), "82")

    def test_5_invalid_weights_are_refused(self):
        before = self.api("GET", "/api/weights")[1]["weights"]
        field = self.set_weight("door_push", "-3")
        self.el("save-weights").click()
        self.wait_text("message", "not saved: weight door_push must be a number >= 0, got -3")
        self.assertIn("invalid", field.get_attribute("class"))
        field = self.set_weight("door_push", "abc")
        self.assertIn("invalid", field.get_attribute("class"), "marked while typing")
        self.el("save-weights").click()
        self.wait_text("message", 'weight door_push must be a number >= 0, got "abc" (not a number)')
        self.shot("05_invalid_weight.png")
        self.assertEqual(self.api("GET", "/api/weights")[1]["weights"], before, "nothing was saved")

        # the server refuses them too, whatever the page does
        code, reply = self.api("POST", "/api/weights", {"weights": {**before, "door_push": -3}})
        self.assertEqual(code, 400)
        self.assertIn("door_push must be a finite number >= 0", reply["error"])
        code, reply = self.api("POST", "/api/weights", {"weights": {**before, "door_push": "abc"}})
        self.assertEqual(code, 400)
        self.assertIn("door_push must be a number, got 'abc'", reply["error"])

        # a rule only the server checks (ordered thresholds) is shown on the page
        self.el("reload-weights").click()
        self.wait(lambda: self.el("weight-door_push").get_attribute("value") == "2", 10, "reload restores 2")
        self.assertNotIn("invalid", self.el("weight-door_push").get_attribute("class"))
        self.set_weight("scan_recent_below_days", "30")
        self.el("save-weights").click()
        self.wait_text("message", "not saved: scan_recent_below_days (30.0) must not exceed scan_old_above_days")
        self.assertIn("invalid", self.el("weight-scan_recent_below_days").get_attribute("class"))
        self.assertEqual(self.api("GET", "/api/weights")[1]["weights"], before)
        self.el("reload-weights").click()
        self.wait(lambda: self.el("weight-scan_recent_below_days").get_attribute("value") == "7", 10)

    def test_6_hazard_confirmation_then_move_and_cancel(self):
        self.choose("sud 1", "CORRIDOR SUD 1 (S1)")
        start = self.page_pose()
        # without the confirmation the stack itself refuses the hazardous route, and the page says so
        code, reply = self.api("POST", "/api/navigate", {"room": "S1", "confirm_hazard": False})
        self.assertEqual(code, 200, reply)
        self.wait(lambda: self.nav_state() == "aborted", 20, "an unconfirmed hazardous goal was not refused")
        self.assertIn("confirm_hazard=true", self.text("nav-state"))
        self.wait_text("message", "robot stopped: the route crosses high-hazard room(s) CORRIDOR SUD 1")
        self.assertLess(math.hypot(self.page_pose()[0] - start[0], self.page_pose()[1] - start[1]), 0.05)
        seq = self.api("GET", "/api/status")[1]["navigation"]["seq"]
        self.el("move").click()
        self.wait(lambda: self.el("hazard-modal").is_displayed(), 20, "no hazard confirmation")
        self.assertIn("CORRIDOR SUD 1", self.text("hazard-rooms"))
        self.assertTrue(self.el("route-warning").is_displayed())
        with self.assertRaises(ElementClickInterceptedException, msg="the dialog must block the page"):
            self.el("plan").click()
        time.sleep(2.0)
        status = self.api("GET", "/api/status")[1]
        self.assertEqual(status["navigation"]["seq"], seq, "no goal may be sent before Confirm")
        self.assertLess(math.hypot(status["pose"]["x"] - start[0], status["pose"]["y"] - start[1]), 0.05)
        self.shot("06_hazard_confirmation.png")

        self.el("hazard-cancel").click()
        self.wait(lambda: not self.el("hazard-modal").is_displayed(), 5)
        self.wait_text("message", "not moving")
        self.assertEqual(self.api("GET", "/api/status")[1]["navigation"]["seq"], seq)

        self.el("move").click()
        self.wait(lambda: self.el("hazard-modal").is_displayed(), 20, "no hazard confirmation the second time")
        self.el("hazard-confirm").click()
        self.wait(lambda: self.nav_state() == "active", 15, "the goal never became active")
        self.wait_text("message", "hazard confirmed")
        self.wait(lambda: math.hypot(self.page_pose()[0] - start[0], self.page_pose()[1] - start[1]) > 0.5, 40,
                  "the displayed pose never moved")
        self.wait_text("progress-text", "waypoint", 10)
        self.assertIn("driving to CORRIDOR SUD 1", self.text("nav-state"))
        self.shot("07_moving.png")

        self.assertTrue(self.el("cancel").is_enabled())
        self.el("cancel").click()
        self.wait(lambda: self.nav_state() == "cancelled", 20, "the goal was never cancelled")
        time.sleep(1.0)  # the robot brakes
        stopped = self.page_pose()
        time.sleep(2.0)
        moved = math.hypot(self.page_pose()[0] - stopped[0], self.page_pose()[1] - stopped[1])
        self.assertLess(moved, 0.1, f"the robot kept moving {moved:.2f} m after Cancel")
        self.assertFalse(self.el("cancel").is_enabled())
        self.shot("08_cancelled.png")

    # -- access control ---------------------------------------------------------------------------------
    def robot_pose(self):
        pose = self.api("GET", "/api/status")[1]["pose"]
        return pose["x"], pose["y"]

    def assert_robot_stays(self, start, goals_before, what):
        time.sleep(3.0)  # a goal that got through would have the robot moving by now
        self.assertEqual(len(self.goals_sent), goals_before, f"{what}: a navigation goal was sent")
        x, y = self.robot_pose()
        self.assertLess(math.hypot(x - start[0], y - start[1]), 0.05, f"{what}: the robot moved")

    def navigate_statuses(self):
        """HTTP statuses of the browser's requests to .../api/navigate since the last call."""
        statuses = []
        for entry in self.driver.get_log("performance"):
            message = json.loads(entry["message"])["message"]
            if message["method"] == "Network.responseReceived":
                response = message["params"]["response"]
                if response["url"].endswith("/api/navigate"):
                    statuses.append(response["status"])
        return statuses

    def test_7_lan_binding_needs_the_token(self):
        lan_url = rospy.get_param("/operator_gui_lan/url")
        with open(rospy.get_param("/operator_gui_lan/token_file")) as f:
            token = f.read().strip()
        start, goals = self.robot_pose(), len(self.goals_sent)
        code, reply = self.api("GET", "/api/status", base=lan_url)
        self.assertEqual(code, 401, reply)
        self.assertIn("token", reply["error"])
        code, reply = self.api("POST", "/api/navigate", {"room": "E"}, base=lan_url)
        self.assertEqual(code, 401, reply)
        code, _ = self.api("POST", "/api/navigate", {"room": "E"}, base=lan_url,
                           headers={"Authorization": "Bearer " + token[::-1]})
        self.assertEqual(code, 401, "a wrong token")
        self.assert_robot_stays(start, goals, "requests without the token")

        self.driver.get(lan_url)  # no cookie yet: the page says what is missing
        self.wait_text("stack-state", "unauthorized")
        self.assertEqual(len(Select(self.el("destination")).options), 0)
        self.shot("09_lan_without_token.png")
        self.driver.get(lan_url + "?token=" + token)
        self.wait(lambda: "token" not in self.driver.current_url, 10, "the token stayed in the address bar")
        self.wait(lambda: len(Select(self.el("destination")).options) == 15, 30, "rooms never appeared with the token")
        self.wait_text("stack-state", "stack running")
        cookie = self.driver.get_cookie("birs_token")
        self.assertTrue(cookie and cookie["httpOnly"] and cookie["sameSite"] == "Strict", cookie)
        code, _ = self.api("GET", "/api/status", base=lan_url, headers={"Authorization": "Bearer " + token})
        self.assertEqual(code, 200)
        self.shot("10_lan_with_token.png")

    def test_8_cross_origin_page_cannot_drive_the_robot(self):
        targets = [self.url, rospy.get_param("/operator_gui_lan/url")]
        page = ATTACK_PAGE.replace("TARGETS", json.dumps(targets)).encode()

        class AttackPage(http.server.BaseHTTPRequestHandler):
            def do_GET(self):
                self.send_response(200)
                self.send_header("Content-Type", "text/html")
                self.end_headers()
                self.wfile.write(page)

            def log_message(self, *_args):
                pass

        # another origin than localhost:PORT; threaded, because Chromium keeps a spare connection open
        # that sends nothing: a one-thread server sits in it and shutdown() waits until the browser drops it (~60 s)
        attacker = http.server.ThreadingHTTPServer(("127.0.0.1", 0), AttackPage)
        threading.Thread(target=attacker.serve_forever, daemon=True).start()
        try:
            self.driver.get(self.url)  # the supervisor's own page is open in the same browser (cookie too)
            self.wait(lambda: len(Select(self.el("destination")).options) == 15, 30)
            self.navigate_statuses()
            start, goals = self.robot_pose(), len(self.goals_sent)
            self.driver.get(f"http://127.0.0.1:{attacker.server_address[1]}/")
            self.wait(lambda: self.driver.execute_script("return window.attackDone === true"), 20,
                      "the attack page never finished")
            results = self.driver.execute_script("return window.results")
            time.sleep(1.0)  # the form posts land
            statuses = self.navigate_statuses()
        finally:
            attacker.shutdown()
            attacker.server_close()
        for target in targets:
            self.assertEqual(results[target + " cors"], "blocked", "a CORS preflight must never be granted")
        self.assertGreaterEqual(len(statuses), 4, f"the browser's requests were not seen: {statuses}")
        self.assertEqual(set(statuses), {403}, statuses)
        self.assert_robot_stays(start, goals, "cross-origin requests")

    def view_box(self):
        return [float(v) for v in self.driver.execute_script(
            "return document.getElementById('map').getAttribute('viewBox')").split()]

    def tile_statuses(self):
        """HTTP status of every full-resolution tile the page shows (fetched again by the page)."""
        return self.driver.execute_async_script("""
            const done = arguments[arguments.length - 1];
            const hrefs = [...document.querySelectorAll('#map-tiles-layer image')].map((i) => i.getAttribute('href'));
            Promise.all(hrefs.map((h) => fetch(h).then((r) => r.status))).then(done, (e) => done(String(e)));""")

    def test_9_zoom_pan_and_tiles_on_a_shrunk_map(self):
        """operator_gui_lan shrinks the map to 700 px (~overview_max_px, 2x): zoomed in, the page loads
        the full-resolution tiles in view; a drag pans without selecting a room; "Whole building"
        goes back to the overview alone."""
        lan_url = rospy.get_param("/operator_gui_lan/url")
        self.driver.get(lan_url)  # the token cookie of test_7
        self.wait(lambda: self.driver.find_elements(By.ID, "map-image"), 30, "the overview never appeared")
        meta = self.driver.execute_async_script(
            "const done = arguments[arguments.length - 1]; fetch('/api/map').then((r) => r.json()).then(done);")
        self.assertGreater(meta["overview"]["scale"], 1, meta)
        self.assertLessEqual(max(meta["overview"]["width"], meta["overview"]["height"]), 700)
        self.assertTrue(meta["tiles"], meta)
        self.assertEqual(self.driver.find_elements(By.CSS_SELECTOR, "#map-tiles-layer image"), [],
                         "no tile while the whole building shows")
        whole = self.view_box()
        for _ in range(3):
            self.el("zoom-in").click()
        zoomed = self.view_box()
        self.assertAlmostEqual(zoomed[2], whole[2] / 8, delta=0.01 * whole[2])
        self.wait(lambda: self.driver.find_elements(By.CSS_SELECTOR, "#map-tiles-layer image"), 10,
                  "zoomed in, no full-resolution tile was loaded")
        statuses = self.tile_statuses()
        self.assertTrue(statuses and set(statuses) == {200}, statuses)
        self.assertLess(len(statuses), meta["tiles"]["rows"] * meta["tiles"]["cols"] + 1)
        selected = self.text("attr-name")
        ActionChains(self.driver).move_to_element(self.el("map")).click_and_hold().move_by_offset(120, 40) \
            .release().perform()
        panned = self.view_box()
        self.assertLess(panned[0], zoomed[0] - 0.5, "dragging right shows what is further west")
        self.assertEqual(self.text("attr-name"), selected, "a drag selected a room")
        self.shot("11_zoomed_tiles.png")
        self.el("zoom-reset").click()
        self.assertEqual(self.view_box(), whole)
        self.wait(lambda: not self.driver.find_elements(By.CSS_SELECTOR, "#map-tiles-layer image"), 10,
                  "the tiles stayed after zooming out")

    def test_9x_export_findings_downloads_the_bcf_the_as_found_ifc_and_the_report(self):  # after test_9
        """On the token-protected LAN page (cookie of test_7): the start room shows the coverage of
        test_6's mission; the button lists the four files, and each link downloads what the
        planner's export service wrote."""
        self.driver.get(rospy.get_param("/operator_gui_lan/url"))
        self.wait(lambda: self.driver.find_elements(By.ID, "map-image"), 30, "the page never loaded")
        self.wait(lambda: len(Select(self.el("destination")).options) == 15, 30, "the rooms never appeared")
        self.choose("ouest", "CORRIDOR OUEST (W)")
        self.assertRegex(self.text("attr-coverage"), r"^[1-9][0-9]* % of its floor seen$",
                         "test_6 drove from this room: its mission measured the coverage")
        self.el("export").click()
        self.wait(lambda: len(self.driver.find_elements(By.CSS_SELECTOR, "#export-files a")) == 4, 30,
                  f"no download links (message: {self.text('message')!r})")
        self.assertIn("findings.bcfzip", self.text("message"))
        for link in self.driver.find_elements(By.CSS_SELECTOR, "#export-files a"):
            got = self.driver.execute_async_script(
                "const done = arguments[arguments.length - 1];"
                "fetch(arguments[0]).then(async (r) => done([r.status, r.headers.get('Content-Disposition'),"
                "new Uint8Array(await r.arrayBuffer()).slice(0, 4).join(',')]));", link.get_attribute("href"))
            name = link.text
            self.assertEqual(got[:2], [200, f'attachment; filename="{name}"'], name)
            magic = {".bcfzip": "80,75,3,4", ".ifc": "73,83,79,45", ".html": "60,33,68,79",  # PK\3\4 ISO- <!DO
                     ".json": "123,10,32,34"}[os.path.splitext(name)[1]]  # {\n "
            self.assertEqual(got[2], magic, name)
        self.shot("12_export.png")

    def test_9y_scan_campaign_preview_start_and_cancel(self):  # last: the campaign drives the robot
        """The Scan campaign panel: Preview draws the rooms plan_campaign plans (every room older
        than 30 days, numbered in visiting order, with their viewpoints; CORRIDOR SUD 1 skipped:
        high hazard, not confirmed); Start runs the campaign server's campaign (its room, coverage
        and ETA on the page); Cancel stops the robot and the table gives each room's outcome."""
        self.driver.get(self.url)
        self.wait(lambda: len(Select(self.el("destination")).options) == 15, 30, "the rooms never appeared")
        if not self.api("GET", "/api/status")[1]["room"]:  # test_6 may have stopped it in a doorway
            self.assertEqual(self.api("POST", "/api/navigate", {"room": "W"})[0], 200)
            self.wait(lambda: self.nav_state() == "succeeded", 60, "the robot never got back to W")
        self.el("campaign-preview").click()
        self.wait(lambda: self.driver.find_elements(By.CSS_SELECTOR, "#campaign-layer .campaign-badge"), 60,
                  f"no campaign preview on the map (message: {self.text('message')!r})")
        plan = self.driver.execute_script("return campaignView.preview")  # what /api/campaign/preview answered
        self.assertTrue(plan["rooms"], plan)  # (not asked again: a plan takes seconds on this loaded machine)
        self.assertEqual(plan["coverage_target"], 0.8)
        badges = [b.text for b in self.driver.find_elements(By.CSS_SELECTOR, "#campaign-layer .campaign-badge")]
        self.assertEqual(badges, [str(i + 1) for i in range(len(plan["rooms"]))], "one number per room, in order")
        self.assertEqual(len(self.driver.find_elements(By.CSS_SELECTOR, "#campaign-layer .campaign-viewpoint")),
                         sum(len(r["viewpoints"]) for r in plan["rooms"]))
        self.assertEqual({r["label"]: r["outcome"] for r in plan["skipped"]}.get("CORRIDOR SUD 1"), "skipped: hazard")
        self.assertIn("CORRIDOR SUD 1: skipped: hazard", self.text("campaign-skipped"))
        old = {r["id"] for r in self.api("GET", "/api/building")[1]["rooms"]
               if r["storey"] == "Niveau 0" and (r["scan_age_days"] is None or r["scan_age_days"] > 30)}
        self.assertLessEqual(old, {r["id"] for r in plan["rooms"] + plan["skipped"]}, "every room older than 30 days")
        listed = self.driver.find_elements(By.CSS_SELECTOR, "#campaign-rooms li")
        self.assertEqual([li.text.split(":")[0] for li in listed], [f"{r['order']}. {r['label']}" for r in plan["rooms"]])
        self.shot("13_campaign_preview.png")

        self.wait(lambda: self.el("campaign-start").is_enabled(), 30, "Start never enabled (campaign server down?)")
        self.el("campaign-start").click()
        self.wait(lambda: self.el("campaign-state").text.startswith("room "), 90,
                  f"the campaign never reached its first room ({self.text('campaign-state')!r})")
        campaign = self.api("GET", "/api/status")[1]["campaign"]
        self.assertEqual(campaign["state"], "running", campaign)
        self.assertIn(campaign["room"], [r["label"] for r in plan["rooms"]])
        # room i of N counts the rooms it drives to: not the ones the plan skipped
        self.assertEqual((campaign["room_count"], campaign["coverage_target"]), (len(plan["rooms"]), 0.8))
        self.wait_text("campaign-progress-text", "coverage", 10)
        self.assertEqual(self.driver.find_element(By.CSS_SELECTOR, "#campaign-layer .campaign-current")
                         .get_attribute("data-room-id"),
                         next(r["id"] for r in plan["rooms"] if r["label"] == campaign["room"]))
        code, reply = self.api("POST", "/api/campaign/start", {"older_than_days": 30})
        self.assertEqual(code, 409, reply)  # a second campaign would preempt this one
        self.shot("14_campaign_running.png")

        self.el("campaign-cancel").click()
        self.wait(lambda: self.el("campaign-state").get_attribute("data-state") == "finished", 90,
                  f"the campaign never ended after Cancel ({self.text('campaign-state')!r})")
        campaign = self.api("GET", "/api/status")[1]["campaign"]
        self.assertEqual(campaign["outcome"], "cancelled", campaign)
        outcomes = {r["label"]: r["outcome"] for r in campaign["result"]["rooms"]}
        self.assertEqual(outcomes["CORRIDOR SUD 1"], "skipped: hazard")
        self.assertIn("cancelled", outcomes.values())
        self.assertTrue(self.el("campaign-results").is_displayed())
        rows = self.driver.find_elements(By.CSS_SELECTOR, "#campaign-results-body tr")
        self.assertEqual([r.find_elements(By.TAG_NAME, "td")[0].text for r in rows],
                         [r["label"] for r in campaign["result"]["rooms"]])
        self.assertTrue(campaign["result"]["report"], "the campaign's report was written")
        self.assertIn(campaign["result"]["report"], self.text("campaign-report"))
        stopped = self.page_pose()
        time.sleep(2.0)
        moved = math.hypot(self.page_pose()[0] - stopped[0], self.page_pose()[1] - stopped[1])
        self.assertLess(moved, 0.1, f"the robot kept moving {moved:.2f} m after the campaign's Cancel")
        self.shot("15_campaign_cancelled.png")

    def storey_options(self):
        return self.driver.execute_script("return [...document.getElementById('storey').options].map((o) => o.text)")

    def test_9z_lift_request_and_a_robot_carried_upstairs(self):  # after the campaign: it changes storey
        """The sample's lift ASCENSEUR A1 joins Niveau 0 and Niveau 1: drawn on the map. A lift request
        asking the supervisor (as the waypoint follower sends it without a lift interface) shows a
        banner; its "Done" reaches the follower's /confirm_lift, which answers that the robot is not
        waiting at a lift, and the page says so. Then "Robot carried to this storey": a spot in a wall
        is refused with the map server's message; a free one switches the stack (/birs/set_storey) and
        the view follows; switched back while the supervisor looks upstairs, the view stays there."""
        self.driver.get(self.url)
        self.wait(lambda: len(Select(self.el("destination")).options) == 15, 30, "the rooms never appeared")
        building = self.api("GET", "/api/building")[1]
        lifts = [t for t in building["transitions"] if t["kind"] == "lift"]
        self.assertEqual([(t["name"], t["storeys"]) for t in lifts], [("ASCENSEUR A1", ["Niveau 0", "Niveau 1"])])
        lift = lifts[0]
        mark = f"#transitions-layer [data-transition-id='{lift['id']}']"
        self.wait(lambda: self.driver.find_elements(By.CSS_SELECTOR, mark), 10, "the lift is not drawn on Niveau 0")
        status = self.api("GET", "/api/status")[1]
        self.assertEqual((status["active_storey"], status["map_storey"], status["lift_requests"]),
                         ("Niveau 0", "Niveau 0", []))

        requests = rospy.Publisher("/birs/lift_requests", LiftRequest, queue_size=2, latch=True)
        request = LiftRequest(robot="", lift=lift["id"], lift_name=lift["name"], from_storey="Niveau 0",
                              to_storey="Niveau 1", position=Point(lift["position"][0], lift["position"][1], 0.0),
                              active=True, message="robot at lift ASCENSEUR A1 on Niveau 0: take it to Niveau 1, "
                                                   "then confirm")
        try:
            requests.publish(request)
            self.wait(lambda: self.driver.find_elements(By.CSS_SELECTOR, "#lift-requests .lift-confirm"), 20,
                      "no banner for the lift request")
            self.assertIn(request.message, self.text("lift-requests"))
            confirm = self.driver.find_element(By.CSS_SELECTOR, "#lift-requests .lift-confirm")
            self.assertEqual(confirm.text, "Done: the robot is on Niveau 1")
            self.shot("16_lift_request.png")
            confirm.click()
            self.wait_text("message", "the robot is not waiting at a lift")  # the follower's own answer
            request.active, request.message = False, ""
            requests.publish(request)
            self.wait(lambda: self.text("lift-requests") == "", 20, "the banner stayed after the request ended")
        finally:
            requests.unregister()

        Select(self.el("storey")).select_by_value("Niveau 1")
        self.wait(lambda: len(Select(self.el("destination")).options) == 3, 10, "Niveau 1's 3 rooms")
        self.el("carried-open").click()
        self.assertEqual(self.text("carried-title"), "Robot carried to storey Niveau 1")
        for field, value in (("carried-x", "56"), ("carried-y", "15")):  # the wall between E1 and the plateaux
            self.el(field).clear()
            self.el(field).send_keys(value)
        self.el("carried-submit").click()
        self.wait_text("message", "occupied cell")
        self.assertEqual(self.text("message"), "set_storey 'Niveau 1': the pose on storey Niveau 1: (56.00, 15.00) "
                                               "is in an occupied cell (concrete)")
        self.assertEqual(self.api("GET", "/api/status")[1]["active_storey"], "Niveau 0", "a refusal changes nothing")
        for field, value in (("carried-x", "60"), ("carried-y", "22"), ("carried-yaw", "90")):  # in E1 PALIER EST
            self.el(field).clear()
            self.el(field).send_keys(value)
        self.el("carried-submit").click()
        self.wait_text("message", "the robot is on storey Niveau 1 now (carried)", 30)
        self.wait(lambda: "Niveau 1 (robot)" in self.storey_options(), 10)
        self.wait(lambda: self.driver.execute_script("return state.mapMeta && state.mapMeta.storey") == "Niveau 1"
                  and self.driver.find_elements(By.ID, "map-image"), 30, "the map of Niveau 1 never showed")
        self.assertFalse(self.el("carried-form").is_displayed())
        self.assertFalse(self.el("storey-note").is_displayed(), "the robot and its map are on Niveau 1 now")
        self.assertEqual(self.api("GET", "/api/status")[1]["map_storey"], "Niveau 1")
        self.shot("17_carried_upstairs.png")

        Select(self.el("storey")).select_by_value("Niveau 0")  # the supervisor looks downstairs, and up again
        Select(self.el("storey")).select_by_value("Niveau 1")
        code, reply = self.api("POST", "/api/storey", {"storey": "Niveau 0", "x": 2.0, "y": 15.0})  # back to the start
        self.assertEqual(code, 200, reply)
        self.wait_text("message", "the robot is on storey Niveau 0 now (carried); still showing Niveau 1, as you chose")
        self.assertEqual(self.driver.execute_script("return document.getElementById('storey').value"), "Niveau 1")
        self.assertIn("Niveau 0 (robot)", self.storey_options())
        self.wait(lambda: self.api("GET", "/api/status")[1]["map_storey"] == "Niveau 0", 30)


#: Served from another origin: what a malicious page in the supervisor's browser could try.
ATTACK_PAGE = """<!doctype html><html><body>
<script>
window.results = {};
async function attack(target) {
  const body = JSON.stringify({room: "E"});
  try {  // a 'simple' request: no preflight, the response is opaque
    await fetch(target + "api/navigate", {method: "POST", mode: "no-cors", headers: {"Content-Type": "text/plain"},
                                          body, credentials: "include"});
    results[target + " simple"] = "sent";
  } catch (e) { results[target + " simple"] = "blocked"; }
  try {  // JSON needs a preflight
    const r = await fetch(target + "api/navigate", {method: "POST", headers: {"Content-Type": "application/json"},
                                                     body, credentials: "include"});
    results[target + " cors"] = "status " + r.status;
  } catch (e) { results[target + " cors"] = "blocked"; }
  const form = document.createElement("form");  // a plain form post into a hidden frame
  form.method = "POST"; form.action = target + "api/navigate"; form.enctype = "text/plain";
  form.target = "sink" + Object.keys(results).length;
  const frame = document.createElement("iframe"); frame.name = form.target; document.body.appendChild(frame);
  const field = document.createElement("input"); field.name = '{"room": "E", "x": "'; field.value = '"}';
  form.appendChild(field); document.body.appendChild(form); form.submit();
}
(async () => { for (const t of TARGETS) await attack(t); setTimeout(() => { window.attackDone = true; }, 1500); })();
</script></body></html>
"""


if __name__ == "__main__":
    rostest.rosrun("birs_tests", "operator_gui_browser_check", OperatorGuiBrowser, sys.argv)
