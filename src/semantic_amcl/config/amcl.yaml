# semantic_amcl parameters: ROS amcl's names, the defaults of ROS 1 amcl's node (noetic
# amcl_node.cpp, not always its wiki page) unless noted.
# Loaded by launch/amcl.launch into the node's private namespace.
# amcl: 100. The sharp product beam model (below) lets KLD shrink a tracking cloud to the minimum;
# 100 particles then cost accuracy (bench/amcl_glass.py, semantic: mean error 0.043 m at 100,
# 0.021 m at 500), and 500 x 60 beams is ~4 ms of ray casting.
min_particles: 500
max_particles: 5000
kld_err: 0.01
kld_z: 0.99
update_min_d: 0.2
update_min_a: 0.5236          # pi / 6
resample_interval: 1          # amcl: 2
recovery_alpha_slow: 0.001    # as amcl_node.cpp (its wiki says 0, off)
recovery_alpha_fast: 0.1      # as amcl_node.cpp (its wiki says 0, off)
recovery_reset: fast          # new: an injection restarts the fast average from the slow one (amcl: both reset)
recovery_fit: best            # new: best particle (default) or mean (amcl), see semantic_amcl.pf.recovery
recovery_candidates: 10       # new: an injected particle is the likelihood-weighted pick of 10 uniform poses (amcl: 1)
recovery_max_candidates: 10000  # new: at most this many candidates per resampling (~75 ms of ray casting)
# new: refine the best 20 candidates by a short local search before the pick: in the sample
# building a robot kidnapped into corridor E is found in 9 of 10 trials (bench/amcl_kidnap.py;
# 5 of 10 without), the rooms in 40 of 40. Safe on real logs thanks to the fast-average reset
# after each injection (semantic_amcl.pf.recovery).
recovery_refine: 20
# new: injected hypotheses are on probation for 20 resamplings, holding at most 30 % of the cloud,
# unless the scan rules the established particles out (share < 1e-9: a kidnapping). Without it
# a random pose fitting one scan better took over a tracked robot on the Freiburg 079 log (lost
# by 33.5 m); with it every run of bench/amcl_real.py (2 logs x 4 models x 10 seeds) stays
# within 0.5 m, and bench/amcl_kidnap.py recovers as before. 0 = off (amcl).
recovery_probation_updates: 20
recovery_probation_share: 0.3
recovery_collapse_share: 1.0e-9
# new: ... and only once the scans of 3 resamplings in a row have ruled them out, the newcomers
# moved by the odometry in between (1 = at once, as before). One scan can rule the tracked cloud
# out when people stand around the robot (issue 34); a kidnapping keeps doing it. Kidnap bench
# (bench/amcl_kidnap.py --trials 10 --target all): 49 of 50 found within 30 s, as before.
recovery_collapse_updates: 3
# new: global localization (no initial pose, ~global_localization) on a large map. 5000 particles
# over Freiburg 079's 410 m2 hold less than one within 0.5 m / 0.2 rad of the robot, and the sharp
# product beam model handed the cloud to the best few of the first scan: 1 of 3 seeds converged
# within 150 scans. While localizing globally the scan's likelihood is tempered to keep the
# effective sample size >= half the cloud, and 10 % of each resampling is scan-picked, refined
# poses (recovery_candidates / recovery_refine): 10 of 10 untuned seeds on Freiburg, 10 of 10 on
# Intel (bench/amcl_real.py --no-tracking --first-seed 200 --global-scans 150); see pf.tempering.
# Global localization ends once the cloud stays converged for 10 updates; tracking is unchanged.
global_ess_fraction: 0.5
global_injection_share: 0.1
global_confirm_updates: 10
transform_tolerance: 0.1
odom_frame_id: odom
base_frame_id: base_link
global_frame_id: map
# amcl's default 0.2 is a poor odometry (0.09 m and 5 deg of noise per 0.2 m step); the
# Jackal's (and jackal_sim2d's: 0.0004 m^2 per m, i.e. alpha3 ~ 0.002) is far better. Too much
# motion noise lets the cloud drift along featureless corridors such as N along the glass
# (bench/amcl_glass.py: mean error 0.18 m at 0.05, 0.10 m at 0.02, 0.08 m at 0.01).
odom_alpha1: 0.02
odom_alpha2: 0.02
odom_alpha3: 0.02
odom_alpha4: 0.02
# The default model and combination are chosen by their worst run, not their mean (issue 34):
# bench/amcl_real.py --seeds 10 --crowds 4 on Intel and Freiburg 079, with and without synthetic
# crowds, worst tracking error over the 40 runs: beam/product 0.44 m, beam/cube_sum 0.39 m,
# likelihood_field/cube_sum 1.06 m, likelihood_field/product 22.9 m (lost with a crowd); and a
# kidnapped robot not found within 30 s (bench/amcl_kidnap.py --trials 10 --target all): product
# 1 of 50, cube_sum 6 of 50. Hence beam / product.
laser_model_type: beam        # beam | likelihood_field (amcl: likelihood_field)
laser_max_beams: 60           # amcl default 30
laser_min_range: -1.0
laser_max_range: -1.0
laser_z_hit: 0.95
laser_z_short: 0.1
laser_z_max: 0.05
laser_z_rand: 0.05
laser_sigma_hit: 0.2
laser_lambda_short: 0.1
laser_likelihood_max_dist: 2.0
# product (the paper's equation) instead of amcl's cube_sum: sharper, so KLD keeps fewer particles
# and, with recovery_candidates, a kidnapped robot is found far more often (bench/amcl_kidnap.py,
# M103 as in tests/integration/amcl_kidnap.test: 60 of 60 trials within 30 s, vs 29 of 40 with cube_sum and
# uniform injection); as good on the real Intel log (bench/amcl_real.py: mean error 0.066 m
# either way) and better along the glass corridor (bench/amcl_glass.py: 0.04 m vs 0.11 m).
laser_beam_combination: product   # cube_sum (amcl) | product
# new: close, unmapped returns (people, pallets, machines around the robot) are left out of the
# update: a beam is dropped when the tracked belief says it is shorter than the map predicts with
# probability > 0.9 (Fox, Burgard & Thrun's distance filter; they used 0.99 on a grid belief,
# which over 16 particles lets crowd beams through), unless more than 90 % of the scan would go
# (then the pose is more likely wrong). Readings longer than the map predicts always count.
# Off: every beam (amcl). Not while localizing globally. See semantic_amcl.sensors.clutter.
laser_clutter_filter: true
laser_clutter_probability: 0.9
laser_clutter_max_share: 0.9
laser_clutter_samples: 16
laser_transparent_classes: [glass]   # new: material classes the lidar sees through
laser_range_method: native    # new: native (C, fast) | march (numpy) | reference (Python, slow); all exact
estimate_from: best_cluster   # amcl: the heaviest cluster's mean | all
save_pose_rate: 0.5
