"""What gets into the database about located equipment: degenerate fits refused, a stored estimate
replaced only by a better one (or when the item moved), a quality people can read, and one clock
for every date written (sim time never becomes 1970)."""
import datetime as dt
import math

import numpy as np
import pytest

from birs_planner import bim

from birs_planner.model import equipment
from birs_planner.ros import convert as rc
from birs_planner.planning.clock import DateClock
from birs_planner.planning.store import BuildingStore
from uwb_equipment.trilateration import geometry_problem, locate_beacon_with_covariance

UTC = dt.timezone.utc
GENERATOR = np.array([59.0, 6.5, 1.0])  # the demo's id34
TAG_Z = 0.3


def ranges_from(path, beacon=GENERATOR, seed=0):
    rng = np.random.default_rng(seed)
    tags = np.column_stack([path, np.full(len(path), TAG_Z)])
    return tags, np.linalg.norm(tags - beacon, axis=1) + rng.normal(0.0, 0.1, len(path))


def drive_back_past_the_tag():
    """The demo's drive back: along x ~ 59, through the Generator's tag, with the follower's wobble."""
    y = np.linspace(0.0, 30.0, 120)
    return np.column_stack([59.0 + 0.3 * np.sin(2.0 * y), y])


def winding_survey():
    s = np.linspace(0.0, 1.0, 200)
    return np.column_stack([55.0 + 8.0 * s, 4.0 + 3.0 * np.sin(6.0 * np.pi * s)])


def item(x, y, sd_x, sd_y, n=70, item_id="id34"):
    return bim.Equipment(id=item_id, name="Generator", position=(x, y, 1.0), covariance_xy=(sd_x ** 2, 0.0, 0.0, sd_y ** 2),
                         n_ranges=n, source="uwb")


# -- degenerate geometry ------------------------------------------------------------------------------
def test_positions_in_line_with_the_tag_are_refused_though_spread_in_two_dimensions():
    path = drive_back_past_the_tag()
    assert geometry_problem(path) is None  # the spread check alone lets it through
    tags, r = ranges_from(path)
    with pytest.raises(ValueError, match="degenerate geometry.*in line with it"):
        locate_beacon_with_covariance(tags, r, GENERATOR[2], "soft_l1")


def test_a_pass_that_cannot_tell_the_side_of_the_tag_is_refused_as_mirror_ambiguous():
    """The e2e's drive back past the Welding station (61.5, 22.0), 2.3 m beside it: one run fitted
    its mirror image across the corridor (56.97, 22.19), sd 0.05 m. With the spread checks relaxed
    (to isolate this one) a pass with 3 cm of wobble fits both sides alike."""
    from uwb_equipment.trilateration import GeometryLimits
    welder = np.array([61.5, 22.0, 1.0])
    y = np.linspace(17.0, 27.0, 92)
    tags, r = ranges_from(np.column_stack([59.2 + 0.03 * np.sin(1.3 * y), y]), welder)
    relaxed = GeometryLimits(min_spread=0.01, max_aspect=1e6, max_condition=1e9)
    with pytest.raises(ValueError, match="ambiguous geometry.*mirror image"):
        locate_beacon_with_covariance(tags, r, welder[2], "soft_l1", limits=relaxed)
    # without the mirror check the same ranges give a confident answer, on either side
    from dataclasses import replace
    fit = locate_beacon_with_covariance(tags, r, welder[2], "soft_l1", limits=replace(relaxed, mirror_cost_ratio=0.0))
    assert min(math.dist(fit.xy, welder[:2]), math.dist(fit.xy, (56.9, 22.0))) < 0.5


def test_a_winding_survey_is_well_conditioned_and_good():
    tags, r = ranges_from(winding_survey())
    fit = locate_beacon_with_covariance(tags, r, GENERATOR[2], "soft_l1")
    assert fit.condition < 3.0
    assert math.dist(fit.xy, GENERATOR[:2]) < 0.05
    assert equipment.quality(fit.covariance_xy) == "good"


# -- quality and replacement ------------------------------------------------------------------------
@pytest.mark.parametrize("sd, expected", [(0.04, "good"), (0.10, "good"), (0.2, "fair"), (0.73, "poor")])
def test_quality_is_the_largest_standard_deviation_in_words(sd, expected):
    assert equipment.quality(item(0, 0, 0.01, sd).covariance_xy) == expected
    assert equipment.quality(item(0, 0, sd, 0.01).covariance_xy) == expected
    assert equipment.quality((0.0, 0.0, 0.0, 0.0)) == ""


def test_a_covariance_that_is_not_one_never_replaces():
    replace, why = equipment.replaces(bim.Equipment(id="a", covariance_xy=(1.0, 2.0, 2.0, 1.0)), item(0, 0, 0.5, 0.5))
    assert not replace and "not a valid" in why


@pytest.fixture
def store(building, tmp_path):
    return BuildingStore(building, str(tmp_path / "site.birs.xml"), now="2026-12-01")


def test_a_worse_fit_never_replaces_a_better_one(store):
    room, replaced, _ = store.register_equipment(item(58.976, 6.534, 0.04, 0.03))
    assert replaced
    before = open(store.database_path, "rb").read()
    # the demo's bad fit: 1.94 m off, sd y 0.73 m, more ranges
    room2, replaced, why = store.register_equipment(item(59.099, 4.559, 0.05, 0.73, n=120))
    assert not replaced and "not better" in why
    assert room2 is not None and room2.id == room.id
    stored = bim.read(store.database_path).equipment
    assert [(q.position[:2], q.n_ranges, q.quality) for q in stored] == [((58.976, 6.534), 70, "good")]
    assert open(store.database_path, "rb").read() == before  # not even rewritten


def test_a_better_fit_replaces_and_a_confident_far_fit_does_not(store):
    store.register_equipment(item(59.10, 6.40, 0.20, 0.15))
    _, replaced, why = store.register_equipment(item(58.99, 6.51, 0.03, 0.02))
    assert replaced and why.startswith("better")
    # the e2e's mirror fit: 4.5 m across the corridor, sd 0.05 m: confident, wrong, not better
    _, replaced, _ = store.register_equipment(item(54.45, 6.5, 0.05, 0.02, n=92))
    assert not replaced
    # a position typed in by hand (no uncertainty) overrides: the generator was carried away
    _, replaced, why = store.register_equipment(bim.Equipment(id="id34", name="Generator", position=(62.0, 6.5, 1.0)))
    assert replaced and "by hand" in why
    stored = bim.read(store.database_path).equipment[0]
    assert stored.position[:2] == (62.0, 6.5) and stored.quality == ""


def test_the_database_says_the_quality_in_words(store):
    store.register_equipment(item(58.976, 6.534, 0.2, 0.1))
    text = open(store.database_path).read()
    assert 'quality="fair"' in text


# -- one clock -----------------------------------------------------------------------------------------
def test_sim_time_stamps_become_dates_after_the_scenario_now():
    clock = DateClock.for_ros("2026-12-01", lambda: 12.0, use_sim_time=True)
    assert clock.date(236.0) == dt.datetime(2026, 12, 1, 0, 3, 56, tzinfo=UTC)
    assert clock.now() == dt.datetime(2026, 12, 1, 0, 0, 12, tzinfo=UTC)


def test_sim_time_without_a_scenario_date_counts_from_the_wall_clock_start_never_1970():
    wall = dt.datetime(2026, 12, 16, 9, 0, tzinfo=UTC).timestamp()
    clock = DateClock.for_ros("", lambda: 100.0, use_sim_time=True, wall_time=lambda: wall)
    assert clock.date(100.0) == dt.datetime(2026, 12, 16, 9, 0, tzinfo=UTC)
    assert clock.date(236.0).year == 2026


def test_wall_clock_ros_time_is_the_date_itself_or_counts_from_the_scenario_now():
    t0 = dt.datetime(2026, 12, 16, 9, 0, tzinfo=UTC).timestamp()
    assert DateClock.for_ros("", lambda: t0, use_sim_time=False).date(t0 + 60).minute == 1
    fixed = DateClock.for_ros("2026-12-01", lambda: t0, use_sim_time=False)
    assert fixed.date(t0 + 60) == dt.datetime(2026, 12, 1, 0, 1, tzinfo=UTC)


def test_a_node_in_a_robot_namespace_dates_by_the_launchs_now_not_the_wall_clock():
    """rospy resolves "now" in the node's namespace (/jackal1/now): the launch's /now is found by
    search_param, so the merger's change dates and the planner server's equipment dates agree."""
    from birs_planner.planning.clock import ros_date_clock
    server = {"/now": "2026-12-01", "/use_sim_time": True}

    def get_param(name, default=None):
        key = name if name.startswith("/") else "/jackal1/merger/" + name[1:] if name.startswith("~") \
            else "/jackal1/" + name
        return server.get(key, default)

    def search_param(name):
        for ns in ("/jackal1/", "/"):
            if ns + name in server:
                return ns + name
        return None
    wall = dt.datetime(2026, 12, 21, 9, 0, tzinfo=UTC).timestamp()
    assert ros_date_clock(get_param, lambda: 26.0, search_param).now() == dt.datetime(2026, 12, 1, 0, 0, 26, tzinfo=UTC)
    # without the search the node would count from the wall clock's day (the bug of issue 33)
    assert DateClock.for_ros(get_param("now", ""), lambda: 26.0, True, wall_time=lambda: wall).now().day == 21
    server["/jackal1/merger/now"] = "2026-11-30"  # its own ~now wins
    assert ros_date_clock(get_param, lambda: 0.0, search_param).now().day == 30


def test_a_registered_sim_stamp_is_stored_as_a_scenario_date(store):
    from birs_msgs.msg import Equipment
    msg = Equipment(id="id34", name="Generator", covariance_xy=[0.001, 0.0, 0.0, 0.001], n_ranges=70, source="uwb")
    msg.position.x, msg.position.y = 58.98, 6.53
    msg.stamp.secs = 236  # /clock of a simulation that started 236 s ago
    store.clock = DateClock.for_ros("2026-12-01", lambda: 0.0, use_sim_time=True)
    store.register_equipment(rc.equipment_from_msg(msg, store.clock.date))
    assert bim.read(store.database_path).equipment[0].stamp == dt.datetime(2026, 12, 1, 0, 3, 56, tzinfo=UTC)
    assert 'stamp="2026-12-01T00:03:56+00:00"' in open(store.database_path).read()
