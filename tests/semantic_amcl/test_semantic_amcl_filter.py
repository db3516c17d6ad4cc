"""The AMCL filter on synthetic drives through the synthetic building (scans from the reference caster).

The truth: the lidar sees through glass (scans are cast with glass transparent); the odometry
drifts (5 % of distance, 2 % of rotation, see semantic_amcl_helpers.noisy_odometry).
"""
import math

import numpy as np
import pytest

from semantic_amcl.amcl import Amcl, AmclError, AmclParams
from semantic_amcl.map import ReferenceCaster, SensorMap
from semantic_amcl.sensors import Scan, ScanError
from semantic_amcl_helpers import noisy_odometry, polyline_poses, simulate_scan, synthetic_building

ANGLES = np.linspace(-math.pi, math.pi, 180, endpoint=False)
FAST = dict(max_particles=2000, laser_max_beams=40)


@pytest.fixture(scope="module")
def building():
    return synthetic_building()


@pytest.fixture(scope="module")
def truth_caster(building):
    return ReferenceCaster(SensorMap.from_grid(building, ("glass",)))


def scans_along(caster, poses, rng, max_range=20.0):
    return [Scan.from_ranges(simulate_scan(caster, p, ANGLES, max_range, rng), ANGLES, 0.05, max_range) for p in poses]


def run(amcl, truth, odom, scans):
    """Errors (m) of the estimate at every filter update, and the particle counts."""
    errors, counts = [], []
    for p, o, s in zip(truth, odom, scans):
        r = amcl.update(o, s)
        if r.updated:
            errors.append(math.hypot(r.estimate.mean[0] - p[0], r.estimate.mean[1] - p[1]))
            counts.append(r.n_particles)
    return np.array(errors), np.array(counts)


def test_converges_from_a_wide_initial_cloud(building, truth_caster):
    rng = np.random.default_rng(10)
    truth = polyline_poses([(12, 11.5), (19.5, 11.5), (19.5, 6), (22, 6)], step=0.1)[::2]
    odom = noisy_odometry(truth, rng)
    scans = scans_along(truth_caster, truth, rng)
    amcl = Amcl(AmclParams(**FAST), building, seed=1)
    # 0.7 m and 0.3 rad off, with a 1 m / 0.5 rad spread
    amcl.initialize(truth[0] + [0.5, -0.5, 0.3], np.diag([1.0, 1.0, 0.25]))
    errors, _ = run(amcl, truth, odom, scans)
    assert errors[0] > 0.3
    assert errors[-10:].mean() < 0.1 and errors[-1] < 0.1


def test_kidnapped_robot_is_recovered(building, truth_caster):
    rng = np.random.default_rng(11)
    room1 = polyline_poses([(2, 2), (6, 2), (6, 8), (2, 8), (2, 2)], step=0.1)[::2][:50]
    room3 = polyline_poses([(18, 4), (22, 4), (22, 8), (18, 8), (18, 4), (22, 4)], step=0.1)[::2]
    truth = np.vstack([room1, room3])
    odom1 = noisy_odometry(room1, rng)
    odom = np.vstack([odom1, noisy_odometry(room3, rng, start=odom1[-1])])  # odometry misses the jump
    scans = scans_along(truth_caster, truth, rng)
    amcl = Amcl(AmclParams(max_particles=3000, laser_max_beams=40), building, seed=2)
    amcl.initialize(truth[0], np.diag([0.05, 0.05, 0.02]))
    errors, counts = run(amcl, truth[:50], odom[:50], scans[:50])
    assert errors[-5:].max() < 0.15
    after, _ = run(amcl, truth[50:], odom[50:], scans[50:])
    assert after[0] > 10.0  # the filter still believes it is in room 1
    recovered = np.flatnonzero(after < 0.2)
    assert recovered.size and after[recovered[0]:].mean() < 0.2  # found, and kept
    assert after[-10:].max() < 0.15


def test_injected_particles_are_picked_by_the_scan(building, truth_caster):
    """recovery_candidates: augmented MCL's new particles are picked among many uniform poses in
    proportion to their likelihood for the last scan. With the product beam model (sharp) they all
    land on the kidnapped robot; uniform ones (amcl, candidates 1) land there ~1 % of the time;
    under cube_sum (flat: a half-matching pose weighs half) the pick barely helps."""
    truth = (20.0, 4.0, 0.0)  # room 3; the filter believes the robot is in room 1
    scan = scans_along(truth_caster, [truth], np.random.default_rng(14))[0]
    near = {}
    for combination in ("product", "cube_sum"):
        for candidates in (1, 20):
            params = AmclParams(max_particles=3000, laser_max_beams=40, recovery_candidates=candidates,
                                laser_beam_combination=combination)
            amcl = Amcl(params, building, seed=5)
            amcl.initialize((3.0, 3.0, 0.0), np.diag([0.05, 0.05, 0.02]))
            amcl.update((0.0, 0.0, 0.0), scan)  # the first scan: scored, remembered
            q = amcl._injected_poses(500)
            d = np.hypot(q[:, 0] - truth[0], q[:, 1] - truth[1])
            yaw = np.abs((q[:, 2] - truth[2] + math.pi) % (2 * math.pi) - math.pi)
            near[combination, candidates] = np.mean((d < 1.0) & (yaw < 0.5))
    assert near["product", 1] < 0.02 and near["cube_sum", 1] < 0.02, near
    assert near["product", 20] > 0.9, near  # measured: 1.0
    assert near["cube_sum", 20] < 0.2, near  # measured: 0.004


def test_refinement_climbs_from_near_poses_to_the_robot(building, truth_caster):
    """recovery_refine: the best candidates are moved uphill in likelihood; from poses 0.71 m and
    10 deg off the robot they end, in the median, within 0.35 m of it and fit the scan far better
    (measured: median 0.22 m, 110 nats)."""
    truth = np.array([20.0, 4.0, 0.0])
    scan = scans_along(truth_caster, [tuple(truth)], np.random.default_rng(15))[0]
    amcl = Amcl(AmclParams(max_particles=500, laser_max_beams=40, laser_beam_combination="product"), building, seed=6)
    rng = np.random.default_rng(7)
    start = truth + np.column_stack([rng.choice([-0.5, 0.5], 40), rng.choice([-0.5, 0.5], 40),
                                     rng.choice([-0.17, 0.17], 40)])
    start_l = amcl.log_likelihood(start, scan)
    poses, log_l = amcl._refine(start, start_l, scan)
    assert np.all(log_l >= start_l) and np.allclose(amcl.log_likelihood(poses, scan), log_l)
    d = np.hypot(poses[:, 0] - truth[0], poses[:, 1] - truth[1])
    assert np.median(d) < 0.35 and np.median(log_l - start_l) > 10.0, (np.median(d), np.median(log_l - start_l))


def test_kld_particle_count_shrinks_once_converged(building, truth_caster):
    rng = np.random.default_rng(12)
    truth = polyline_poses([(3, 11.5), (14, 11.5), (11.5, 11.5), (11.5, 6)], step=0.1)[::2]
    odom = noisy_odometry(truth, rng)
    scans = scans_along(truth_caster, truth, rng)
    # odometry noise closer to the simulated one (amcl's 0.2 is a very noisy robot)
    alphas = dict(odom_alpha1=0.02, odom_alpha2=0.02, odom_alpha3=0.02, odom_alpha4=0.02, laser_max_beams=40)
    for combination, final in (("cube_sum", 1700), ("product", 600)):
        amcl = Amcl(AmclParams(laser_beam_combination=combination, **alphas), building, seed=3)
        amcl.initialize(truth[0], np.diag([0.5, 0.5, 0.2]))
        assert amcl.particles.shape[0] == 5000  # max_particles
        errors, counts = run(amcl, truth, odom, scans)
        assert np.median(counts[-10:]) < final, combination  # measured: ~1200 (cube_sum), ~250 (product)
        assert errors[-5:].max() < 0.1, combination


def test_global_localization(building, truth_caster):
    rng = np.random.default_rng(13)
    truth = polyline_poses([(18, 4), (22, 4), (22, 8), (18, 8), (18, 4)], step=0.1)[::2]
    odom = noisy_odometry(truth, rng)
    scans = scans_along(truth_caster, truth, rng)
    amcl = Amcl(AmclParams(max_particles=4000, laser_max_beams=40, laser_beam_combination="product"), building, seed=4)
    amcl.global_localization()
    assert amcl.particles.shape[0] == 4000 and amcl.estimate.n_clusters > 100
    errors, _ = run(amcl, truth, odom, scans)
    assert errors[-10:].max() < 0.15


def test_likelihood_field_model_tracks(building, truth_caster):
    rng = np.random.default_rng(14)
    truth = polyline_poses([(3, 11.5), (19.5, 11.5), (19.5, 6)], step=0.1)[::2]
    odom = noisy_odometry(truth, rng)
    scans = scans_along(truth_caster, truth, rng)
    amcl = Amcl(AmclParams(laser_model_type="likelihood_field", **FAST), building, seed=5)
    amcl.initialize(truth[0] + [0.2, -0.2, 0.1], np.diag([0.1, 0.1, 0.05]))
    errors, _ = run(amcl, truth, odom, scans)
    assert errors[-10:].mean() < 0.1


def test_update_thresholds_and_nomotion_update(building, truth_caster):
    rng = np.random.default_rng(15)
    amcl = Amcl(AmclParams(update_min_d=0.2, update_min_a=0.5, **FAST), building, seed=6)
    pose = np.array([5.0, 11.5, 0.0])
    amcl.initialize(pose, np.diag([0.01, 0.01, 0.01]), n=500)
    scan = scans_along(truth_caster, [pose], rng)[0]
    assert amcl.update(pose, scan).updated  # the first scan always updates
    assert not amcl.update(pose + [0.1, 0.1, 0.2], scan).updated  # 0.14 m, 0.2 rad: below both
    assert amcl.update(pose + [0.15, 0.15, 0.0], scan).updated  # 0.21 m
    assert amcl.update(pose + [0.15, 0.15, 0.6], scan).updated  # 0.6 rad
    assert not amcl.update(pose + [0.15, 0.15, 0.6], scan).updated
    amcl.request_nomotion_update()
    assert amcl.update(pose + [0.15, 0.15, 0.6], scan).updated
    amcl2 = Amcl(AmclParams(resample_interval=2, **FAST), building, seed=7)
    amcl2.initialize(pose, np.diag([0.01, 0.01, 0.01]), n=300)
    results = [amcl2.update(pose + [0.3 * k, 0, 0], scan) for k in range(4)]
    assert [r.resampled for r in results] == [False, True, False, True]


def test_bad_input_is_rejected_with_a_reason(building):
    amcl = Amcl(AmclParams(**FAST), seed=8)
    with pytest.raises(AmclError, match="no map"):
        amcl.update((0, 0, 0), Scan.from_ranges([1.0], [0.0], 0.0, 10.0))
    with pytest.raises(AmclError, match="map"):
        amcl.global_localization()
    amcl.set_map(building)
    with pytest.raises(AmclError, match="no particles"):
        amcl.update((0, 0, 0), Scan.from_ranges([1.0], [0.0], 0.0, 10.0))
    with pytest.raises(ValueError, match="initial pose"):
        amcl.initialize((1.0, float("nan"), 0.0), np.eye(3))
    with pytest.raises(ValueError, match="covariance"):
        amcl.initialize((1.0, 2.0, 0.0), np.full((3, 3), np.inf))
    with pytest.raises(ValueError, match="positive semi-definite"):
        amcl.initialize((1.0, 2.0, 0.0), -np.eye(3))
    amcl.initialize((5.0, 11.5, 0.0), np.eye(3) * 0.01, n=200)
    with pytest.raises(ValueError, match="odometry pose"):
        amcl.update((0, float("inf"), 0), Scan.from_ranges([1.0], [0.0], 0.0, 10.0))
    with pytest.raises(ScanError):
        amcl.update((0, 0, 0), Scan.from_ranges([float("nan")] * 3, [0.0, 0.1, 0.2], 0.0, 10.0))
    with pytest.raises(ValueError, match="laser_model_type"):
        AmclParams(laser_model_type="sonar")
    with pytest.raises(ValueError, match="min_particles"):
        AmclParams(min_particles=10, max_particles=5)
    with pytest.raises(ValueError, match="recovery_candidates"):
        AmclParams(recovery_candidates=0)
    with pytest.raises(ValueError, match="recovery_max_candidates"):
        AmclParams(recovery_max_candidates=0)
    with pytest.raises(ValueError, match="global_ess_fraction"):
        AmclParams(global_ess_fraction=1.5)
    with pytest.raises(ValueError, match="global_injection_share"):
        AmclParams(global_injection_share=-0.1)
    with pytest.raises(ValueError, match="global_confirm_updates"):
        AmclParams(global_confirm_updates=0)
    with pytest.raises(ValueError, match="recovery_collapse_updates"):
        AmclParams(recovery_collapse_updates=0)
    with pytest.raises(ValueError, match="laser_clutter_probability"):
        AmclParams(laser_clutter_probability=1.0)
    with pytest.raises(ValueError, match="laser_clutter_max_share"):
        AmclParams(laser_clutter_max_share=0.0)
    with pytest.raises(ValueError, match="laser_clutter_samples"):
        AmclParams(laser_clutter_samples=0)
    assert AmclParams.from_dict({"laser_clutter_filter": "false"}).laser_clutter_filter is False
    assert AmclParams.from_dict({"laser_clutter_filter": True}).laser_clutter_filter is True
    with pytest.raises(ValueError, match="laser_clutter_filter"):
        AmclParams.from_dict({"laser_clutter_filter": "maybe"})
    p = AmclParams.from_dict({"laser_transparent_classes": ["glass", "door"], "odom_alpha1": 1, "max_particles": 2000.0,
                              "use_map_topic": True})
    assert p.laser_transparent_classes == ("glass", "door") and p.max_particles == 2000 and p.odom_alpha1 == 1.0
    assert isinstance(p.max_particles, int)
    with pytest.raises(ValueError, match="max_particles"):
        AmclParams.from_dict({"max_particles": 10.5})
    with pytest.raises(ValueError, match="kld_err"):
        AmclParams.from_dict({"kld_err": "lots"})


def test_poses_outside_free_space_are_impossible(building, truth_caster):
    rng = np.random.default_rng(16)
    amcl = Amcl(AmclParams(**FAST), building, seed=9)
    pose = np.array([5.0, 11.5, 0.0])
    scan = scans_along(truth_caster, [pose], rng)[0]
    poses = np.array([pose, [5.0, 14.0, 0.0], [0.1, 5.0, 0.0], [-3.0, 5.0, 0.0], [30.0, 5.0, 0.0]])
    log_l = amcl.log_likelihood(poses, scan)
    # outdoors (free) is possible, in a wall or off the map is not
    assert np.isfinite(log_l[:2]).all() and np.isneginf(log_l[2:]).all()


def test_people_around_the_robot_are_left_out_of_the_scan(building, truth_caster):
    """Six people (not in the map) 0.6-0.9 m around a robot turning in a room: the filter leaves
    their beams out (sensors.clutter) and stays on the truth; a scan of mapped walls only loses
    no beam."""
    import copy
    from semantic_amcl_helpers import FURNITURE, _box
    rng = np.random.default_rng(21)
    world = copy.deepcopy(building)
    centre = (12.0, 3.0)
    for k in range(6):
        a, d = 0.4 + k * 1.0, 0.6 + 0.06 * k
        x, y = centre[0] + d * math.cos(a), centre[1] + d * math.sin(a)
        _box(world, x - 0.15, y - 0.15, x + 0.15, y + 0.15, FURNITURE)
    crowd = ReferenceCaster(SensorMap.from_grid(world, ("glass",)))
    truth = np.array([(centre[0], centre[1], 0.1 * k) for k in range(130)])  # two turns in place
    odom = noisy_odometry(truth, rng)
    amcl = Amcl(AmclParams(**FAST), building, seed=22)
    amcl.initialize(truth[0], np.diag([0.01, 0.01, 0.003]))
    quiet = scans_along(truth_caster, truth[:1], rng)[0]
    amcl.update(odom[0], quiet)
    assert amcl.last_clutter_beams == 0
    dropped, errors = [], []
    for p, o, s in zip(truth, odom, scans_along(crowd, truth, rng)):
        if amcl.update(o, s).updated:
            dropped.append(amcl.last_clutter_beams)
            errors.append(math.hypot(*(amcl.estimate.mean[:2] - p[:2])))
    assert min(dropped) >= 0.3 * amcl.params.laser_max_beams  # most people's beams go
    assert max(errors) < 0.2
