"""Sensor models: odometry (motion) and laser (beam model, likelihood field), over all particles at
once, and the filter of close, unmapped returns both laser models are fed through."""
from .beam_model import BeamModelParams, beam_log_weights, beam_probabilities, beam_values, combine_beams
from .clutter import ClutterParams, clutter_beams
from .likelihood_field import LikelihoodField, LikelihoodFieldParams, likelihood_field_log_weights, likelihood_field_values
from .odometry import DiffDriveParams, angle_diff, odometry_delta, sample_odometry
from .scan import Scan, ScanError

__all__ = ["BeamModelParams", "beam_log_weights", "beam_probabilities", "beam_values", "combine_beams", "ClutterParams",
           "clutter_beams", "LikelihoodField", "LikelihoodFieldParams", "likelihood_field_log_weights",
           "likelihood_field_values", "DiffDriveParams", "angle_diff", "odometry_delta", "sample_odometry", "Scan",
           "ScanError"]
