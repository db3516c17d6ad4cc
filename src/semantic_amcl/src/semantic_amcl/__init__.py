"""semantic_amcl: adaptive Monte Carlo localisation whose laser model knows the material classes.

Pure Python + numpy/scipy, no ROS (the node ``nodes/amcl`` glues it to ROS). Laid out like
ROS amcl, one file per concept like Beluga:

* :mod:`semantic_amcl.map` -- :class:`~semantic_amcl.map.SensorMap` (which cells stop a
  sensor's beams), the reference and fast ray casters, the class-aware distance field;
* :mod:`semantic_amcl.sensors` -- odometry motion model, beam model, likelihood field, scans;
* :mod:`semantic_amcl.pf` -- low-variance resampling, KLD-sampling, augmented MCL,
  uniform free-space sampling, clustered pose estimate;
* :mod:`semantic_amcl.amcl` -- :class:`~semantic_amcl.amcl.Amcl`, the filter, and
  :class:`~semantic_amcl.amcl.AmclParams`, its parameters under their ROS amcl names.
"""
