"""Routes between storeys (issue 37): a lift is a hyperedge between the rooms at its spot on each
storey it serves, weighed w_lift; a stair never joins storeys for the robot; without a transition
the plan is refused with the clear error."""
import pytest

from birs_planner import bim
from birs_planner.bim.site_file import read_site_file, with_site_lifts
from birs_planner.model.transitions import Transition, find_transitions
from birs_planner.planning.planner import Planner, PlanningError
from birs_planner.planning.store import BuildingStore


def rect(x0, y0, x1, y1):
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


def room(rid, storey, x0, y0, x1, y1):
    return bim.Room(id=rid, name=rid, storey=storey, footprint=rect(x0, y0, x1, y1),
                    center=((x0 + x1) / 2, (y0 + y1) / 2), area_m2=(x1 - x0) * (y1 - y0))


def door(did, storey, x, y, back, swing):
    return bim.Door(id=did, name=did, storey=storey, center=(x, y, 0), swing_direction=(1, 0), width=1,
                    back_room=back, swing_room=swing)


def two_storeys():
    """L0: A | C (door d0 at x=4); L1: B | D (door d1), B right above A, D above C. Exterior doors
    on both storeys: "outside" must stay no staircase."""
    rooms = [room("A", "L0", 0, 0, 4, 4), room("C", "L0", 4, 0, 8, 4),
             room("B", "L1", 0, 0, 4, 4), room("D", "L1", 4, 0, 8, 4)]
    doors = [door("d0", "L0", 4, 2, "A", "C"), door("d1", "L1", 4, 2, "B", "D"),
             door("x0", "L0", 0, 2, bim.OUTSIDE, "A"), door("x1", "L1", 8, 2, "D", bim.OUTSIDE)]
    return bim.Building(name="two", storeys=[bim.Storey("L0", "L0", 0.0), bim.Storey("L1", "L1", 3.0)],
                        rooms=rooms, doors=doors)


LIFT = Transition(id="lift1", name="L1", kind="lift", position=(1.0, 1.0), storeys=["L0", "L1"], source="test")


def test_a_route_between_storeys_rides_the_lift_and_says_so():
    b = two_storeys()
    route = Planner(b, [LIFT]).plan("C", "D", now="2026-12-01")
    assert [(s.kind, s.id) for s in route.steps] == [
        ("room", "C"), ("door", "d0"), ("room", "A"), ("lift", "lift1"), ("room", "B"), ("door", "d1"), ("room", "D")]
    ride = route.steps[3]
    assert (ride.from_storey, ride.storey, ride.position) == ("L0", "L1", (1.0, 1.0))
    assert ride.weight == b.weights.w_lift
    assert route.storey == "L0" and route.storeys == ["L0", "L1"]
    assert [s.storey for s in route.steps] == ["L0", "L0", "L0", "L1", "L1", "L1", "L1"]
    assert "lift L1 from L0 to L1" in route.message
    assert route.to_json()["storeys"] == ["L0", "L1"]
    assert route.to_json()["semantic_path"][3]["from_storey"] == "L0"


def test_the_ride_weighs_w_lift():
    b = two_storeys()
    base = Planner(b, [LIFT]).plan("A", "B", now="2026-12-01")
    b.weights = b.weights.with_values(w_lift=55.0)
    dear = Planner(b, [LIFT]).plan("A", "B", now="2026-12-01")
    assert [s.id for s in dear.steps] == ["A", "lift1", "B"]
    assert dear.total_weight - base.total_weight == pytest.approx(55.0 - b.weights.with_values(w_lift=20.0).w_lift)
    assert dear.total_weight == pytest.approx(dear.steps[0].weight + 55.0 + dear.steps[2].weight)


def test_a_route_on_one_storey_takes_the_lift_only_when_it_is_the_way():
    b = two_storeys()
    planner = Planner(b, [LIFT, Transition(id="lift2", name="L2", kind="lift", position=(7.0, 1.0),
                                           storeys=["L0", "L1"])])
    assert [s.id for s in planner.plan("A", "C", now="2026-12-01").steps] == ["A", "d0", "C"]
    b.doors = [d for d in b.doors if d.id != "d0"]  # A and C only meet through storey L1 now
    route = Planner(b, planner.transitions).plan("A", "C", now="2026-12-01")
    assert [s.id for s in route.steps] == ["A", "lift1", "B", "d1", "D", "lift2", "C"]
    assert route.storeys == ["L0", "L1", "L0"] and not route.via_outside


def test_without_a_transition_the_clear_error_stays():
    with pytest.raises(PlanningError, match="no route from A on storey L0 to D on storey L1: no lift or passable "
                                            "ramp joins those storeys"):
        Planner(two_storeys(), []).plan("A", "D")


def test_a_stair_never_joins_storeys_and_an_impassable_ramp_neither():
    stair = Transition(id="s1", name="Treppe", kind="stair", position=(1.0, 1.0), storeys=["L0", "L1"], passable=False)
    steep = Transition(id="r1", name="Rampe", kind="ramp", position=(6.0, 1.0), storeys=["L0", "L1"], passable=False,
                       slope=0.3)
    with pytest.raises(PlanningError, match="no lift or passable ramp joins those storeys"):
        Planner(two_storeys(), [stair, steep]).plan("A", "D")
    gentle = Transition(id="r2", name="Rampe", kind="ramp", position=(6.0, 1.0), storeys=["L0", "L1"], slope=0.05)
    route = Planner(two_storeys(), [stair, gentle]).plan("A", "D", now="2026-12-01")
    assert [s.id for s in route.steps] == ["A", "d0", "C", "r2", "D"]
    assert "ramp Rampe from L0 to L1" in route.message


def test_a_lift_whose_spot_is_in_no_room_of_a_storey_does_not_serve_it():
    lost = Transition(id="lift9", name="L9", kind="lift", position=(20.0, 20.0), storeys=["L0", "L1"])
    with pytest.raises(PlanningError, match="no chain of doors, passages and lifts joins them"):
        Planner(two_storeys(), [lost]).plan("A", "D")


def test_the_outside_is_no_staircase_even_with_a_lift():
    b = two_storeys()
    b.doors = [d for d in b.doors if d.id != "d1"]  # D only from outside, through x1 on L1
    with pytest.raises(PlanningError, match="no route from A on storey L0 to D on storey L1"):
        Planner(b, [LIFT]).plan("A", "D")


def test_a_lift_element_of_the_model_gives_the_route(tmp_path):
    """No transitions given: the planner finds them in the model (a lift-named space on each storey)."""
    b = two_storeys()
    b.rooms += [room("LA", "L0", 0, 4, 2, 6), room("LB", "L1", 0, 4, 2, 6)]
    b.rooms[-2].long_name = b.rooms[-1].long_name = "ELEVATOR"
    b.doors += [door("dl0", "L0", 1, 4, "A", "LA"), door("dl1", "L1", 1, 4, "B", "LB")]
    found = [t for t in find_transitions(b) if t.kind == "lift"]
    assert [t.storeys for t in found] == [["L0", "L1"]]
    route = Planner(b).plan("C", "D", now="2026-12-01")
    assert [s.id for s in route.steps] == ["C", "d0", "A", "dl0", "LA", found[0].id, "LB", "dl1", "B", "d1", "D"]


def test_a_site_file_hoist_gives_the_route_and_the_store_keeps_it(tmp_path):
    site = tmp_path / "site.yaml"
    site.write_text("lifts:\n  - {name: hoist, x: 6.0, y: 3.0, storeys: [L0, L1]}\n")
    b = two_storeys()
    transitions = with_site_lifts(find_transitions(b), read_site_file(str(site), b))
    store = BuildingStore(b, str(tmp_path / "db.birs.xml"), now="2026-12-01", transitions=transitions)
    route = store.plan("A", "D")
    assert [s.id for s in route.steps] == ["A", "d0", "C", "site:hoist", "D"]
    assert store.transitions[0].id == "site:hoist"


def test_where_a_shaft_is_no_room_the_lift_lands_on_the_nearest_room_within_2_m():
    from birs_planner.model.transitions import landing_room
    b = two_storeys()
    beside = Transition(id="lift3", name="L3", kind="lift", position=(9.0, 1.0), storeys=["L0", "L1"])
    assert landing_room(b, beside, "L0").id == "C" and landing_room(b, beside, "L1").id == "D"
    far = Transition(id="lift4", name="L4", kind="lift", position=(11.0, 1.0), storeys=["L0", "L1"])
    assert landing_room(b, far, "L0") is None
    route = Planner(b, [beside]).plan("A", "B", now="2026-12-01")
    assert [s.id for s in route.steps] == ["A", "d0", "C", "lift3", "D", "d1", "B"]


def test_the_car_is_floor_on_every_storey_it_serves_and_walls_stay():
    """A shaft beside room C (x > 8) that is no room: the car and its doorway become free floor."""
    from birs_planner.grid.rasterize import rasterize
    b = two_storeys()
    shaft = Transition(id="lift3", name="L3", kind="lift", position=(8.6, 1.0), storeys=["L0", "L1"],
                       half_size=(0.3, 0.3))
    for storey in ("L0", "L1"):
        without = rasterize(b, storey=storey, transitions=[])
        grid = rasterize(b, storey=storey, transitions=[shaft])
        assert without.position_problem(8.6, 1.0).endswith("unknown space (outside every room)")
        assert grid.position_problem(8.6, 1.0) == "" and grid.position_problem(8.1, 1.0) == ""
        assert grid.position_problem(8.6, 2.5) != ""  # beyond the car and its doorway: still unknown
        assert (grid.occupancy[without.occupancy == 100] == 100).all(), "a car never opens a wall"


def test_position_problem_says_why_the_robot_cannot_stand_there():
    import numpy as np
    from birs_planner.grid.gridmap import GridMap
    occupancy = np.zeros((20, 20), dtype=np.int8)
    occupancy[:, 10] = 100
    occupancy[:, 15:] = -1
    grid = GridMap(occupancy, 0.1, (0.0, 0.0))
    assert grid.position_problem(0.5, 0.5) == ""
    assert "off the map ([0.0, 2.0] x [0.0, 2.0] m)" in grid.position_problem(5.0, 0.5)
    assert "occupied cell (free)" in grid.position_problem(1.05, 0.5)
    assert "unknown space" in grid.position_problem(1.75, 0.5)
    assert "not a position" in grid.position_problem(float("nan"), 0.5)


def test_rviz_markers_of_one_storey_clear_those_of_the_storey_before():
    from visualization_msgs.msg import Marker
    from birs_planner.reporting.markers import building_markers, campaign_markers
    b = two_storeys()
    upper = building_markers(b, storey="L1").markers
    assert upper[0].action == Marker.DELETEALL
    assert sorted(m.text for m in upper if m.ns == "room_names") == ["B", "D"]
    only_clear = campaign_markers(None, b).markers
    assert [m.action for m in only_clear] == [Marker.DELETEALL]
