"""The merger's snapshot: a restarted merger continues the same map with the same change ids, and
refuses a snapshot of another launch, another prior or a damaged file (changing nothing)."""
import datetime as dt
import math

import numpy as np
import pytest

from bim_map_merge import change_detection as cd
from bim_map_merge import change_tracker as ct
from bim_map_merge import snapshot, synthetic
from bim_map_merge.log_odds import LogOddsParams
from bim_map_merge.merged_map import MergedMap

ANGLES = np.linspace(-math.pi, math.pi, 360, endpoint=False)
T0 = dt.datetime(2026, 12, 2, 10, 0, tzinfo=dt.timezone.utc)


@pytest.fixture(scope="module")
def world():
    return synthetic.floor(width=12.0, height=8.0)


@pytest.fixture(scope="module")
def session_before_kill(world):
    """A merger that saw a box and a cleared change, then was killed: (merged, tracker)."""
    truth = synthetic.with_box(world, (3.0, 5.5), (0.6, 0.4))
    merged, rng = MergedMap(world), np.random.default_rng(0)
    for pose in synthetic.drive(truth, step=0.75):
        merged.integrate_scan(pose, ANGLES, synthetic.scan(truth, pose, ANGLES, 10.0, 0.02, rng), 10.0)
    tracker = ct.ChangeTracker()
    result = tracker.update(merged, cd.detect(merged), now=T0)
    assert len(result.added) == 1
    tracker.cleared_ids.add("chg7")  # cleared this session, not committed yet
    return merged, tracker


def restarted(world, tmp_path, merged, tracker, session="s1", digest=None, reload_session="s1", reload_digest=None):
    path = str(tmp_path / "merger.snapshot.npz")
    snapshot.write(snapshot.take(merged, tracker, digest or world.digest(), session), path)
    fresh_map, fresh_tracker = MergedMap(world), ct.ChangeTracker()
    why_not = snapshot.restore(path, fresh_map, fresh_tracker, reload_digest or world.digest(), reload_session)
    return why_not, fresh_map, fresh_tracker


def test_a_restarted_merger_continues_the_map_and_keeps_change_ids(world, tmp_path, session_before_kill):
    merged, tracker = session_before_kill
    why_not, again, again_tracker = restarted(world, tmp_path, merged, tracker)
    assert why_not is None
    np.testing.assert_array_equal(again.log_odds, merged.log_odds)
    np.testing.assert_array_equal(again.hits, merged.hits)
    assert again.scans == merged.scans and again.touched == merged.touched
    assert [(c.id, c.first_seen) for c in again_tracker.changes] == [(c.id, c.first_seen) for c in tracker.changes]
    assert again_tracker.cleared_ids == {"chg7"}
    # the next round matches the box with the change it already has: no second id
    result = again_tracker.update(again, cd.detect(again), now=T0 + dt.timedelta(minutes=1))
    assert not result.added and [c.id for c in again_tracker.changes] == [tracker.changes[0].id]
    assert again_tracker.changes[0].first_seen == T0


def test_a_restarted_tracker_without_the_snapshot_would_start_over(world, session_before_kill):
    """Why the snapshot is needed: from the prior alone the box is unknown after a restart."""
    assert cd.detect(MergedMap(world)) == []


@pytest.mark.parametrize("kwargs, reason", [
    ({"reload_session": "s2"}, "earlier launch"),
    ({"reload_digest": "0" * 40}, "another prior"),
])
def test_a_snapshot_of_another_launch_or_prior_is_not_restored(world, tmp_path, session_before_kill, kwargs, reason):
    why_not, again, again_tracker = restarted(world, tmp_path, *session_before_kill, **kwargs)
    assert reason in why_not
    assert again.scans == 0 and again_tracker.changes == [] and not again_tracker.cleared_ids


def test_a_missing_or_damaged_snapshot_changes_nothing(world, tmp_path, session_before_kill):
    merged, tracker = session_before_kill
    fresh, fresh_tracker = MergedMap(world), ct.ChangeTracker()
    assert "no snapshot" in snapshot.restore(str(tmp_path / "none.npz"), fresh, fresh_tracker, world.digest(), "s1")
    path = tmp_path / "merger.snapshot.npz"
    snapshot.write(snapshot.take(merged, tracker, world.digest(), "s1"), str(path))
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])  # a kill mid-copy by hand, a full disk...
    why_not = snapshot.restore(str(path), fresh, fresh_tracker, world.digest(), "s1")
    assert "snapshot" in why_not and str(path) in why_not
    assert fresh.scans == 0 and fresh_tracker.changes == []
    assert list(tmp_path.glob("*.tmp")) == []


def test_a_later_snapshot_reuses_the_earlier_ones_arrays_and_holds_the_new_map(world, tmp_path, session_before_kill):
    merged, tracker = session_before_kill
    first = snapshot.take(merged, tracker, world.digest(), "s1")
    assert first.state["log_odds"] is not merged.log_odds  # a copy: scans may go on while it is written
    grown = MergedMap(world)
    grown.restore(first.state)
    grown.integrate_scan((6.0, 4.0, 0.0), ANGLES, np.full(ANGLES.size, 2.0), 10.0)
    second = snapshot.take(grown, tracker, world.digest(), "s1", reuse=first)
    assert second.state["log_odds"] is first.state["log_odds"]  # no new map-sized arrays
    np.testing.assert_array_equal(second.state["log_odds"], grown.log_odds)
    np.testing.assert_array_equal(second.state["misses"], grown.misses)
    other = MergedMap(synthetic.floor(width=6.0, height=4.0))  # another prior: fresh arrays of its shape
    assert snapshot.take(other, tracker, "d", "s1", reuse=second).state["hits"].shape == other.hits.shape


def test_a_snapshot_with_uint32_counts_from_before_still_restores(world, session_before_kill):
    merged, _ = session_before_kill
    old = merged.state()
    old["hits"], old["misses"] = old["hits"].astype(np.uint32), old["misses"].astype(np.uint32)
    old["hits"].flat[0] = 70000  # more than uint16 counts hold: kept at the most they can
    again = MergedMap(world)
    again.restore(old)
    assert again.hits.dtype == np.uint16
    np.testing.assert_array_equal(again.misses, merged.misses)
    assert again.hits.flat[0] == np.iinfo(np.uint16).max
    np.testing.assert_array_equal(again.hits.flat[1:], merged.hits.flat[1:])
    bad = dict(old, hits=old["hits"].astype(np.int64))
    with pytest.raises(ValueError, match="snapshot hits is int64"):
        MergedMap(world).restore(bad)


def test_counts_stop_at_their_maximum_instead_of_wrapping(world):
    from bim_map_merge.merged_map import COUNT_MAX
    m = MergedMap(world)
    m.hits.flat[3] = COUNT_MAX - 1
    cells = np.array([3, 4])
    for _ in range(3):
        m.apply(cells, np.zeros(0, dtype=np.int64))
    assert m.hits.flat[3] == COUNT_MAX and m.hits.flat[4] == 3


def test_the_prior_is_cached_by_content_and_scans_never_touch_the_cache(tmp_path):
    world = synthetic.floor(width=6.0, height=4.0)
    built = MergedMap(world, cache_dir=tmp_path)
    files = list(tmp_path.glob("merger_prior_v1_*.npy"))
    assert len(files) == 1
    cached = np.load(files[0])
    np.testing.assert_array_equal(built.log_odds, MergedMap(world).log_odds)
    loaded = MergedMap(world, cache_dir=tmp_path)
    assert isinstance(loaded.log_odds, np.memmap) and loaded.log_odds.flags.writeable
    loaded.integrate_scan((3.0, 2.0, 0.0), np.linspace(-1.5, 1.5, 90), np.full(90, 1.5), 8.0)
    assert not np.array_equal(loaded.log_odds, cached), "the scan changed the map"
    np.testing.assert_array_equal(np.load(files[0]), cached)  # ... not the cache file
    np.testing.assert_array_equal(MergedMap(world, cache_dir=tmp_path).log_odds, cached)
    other = MergedMap(world, LogOddsParams(prior_free=0.3), cache_dir=tmp_path)
    assert len(list(tmp_path.glob("merger_prior_v1_*.npy"))) == 2
    assert not np.array_equal(other.log_odds, cached)
