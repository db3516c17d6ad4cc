"""The node's pose algebra: map -> odom from an estimate, beam directions of a mounted laser."""
import math

import numpy as np
import pytest

from semantic_amcl.transforms import beam_angles_in_base, compose, inverse, map_to_odom


def test_map_to_odom_puts_the_odometry_on_the_estimate():
    rng = np.random.default_rng(0)
    for _ in range(20):
        estimate = (rng.uniform(-20, 20), rng.uniform(-20, 20), rng.uniform(-math.pi, math.pi))
        odom = (rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-math.pi, math.pi))
        mto = map_to_odom(estimate, odom)
        back = compose(mto, odom)  # map -> odom -> base_link
        assert back[:2] == pytest.approx(estimate[:2], abs=1e-9)
        assert math.remainder(back[2] - estimate[2], 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
        ident = compose(odom, inverse(odom))
        assert ident == pytest.approx((0.0, 0.0, 0.0), abs=1e-9)


def test_beam_directions_of_mounted_lasers():
    angles = np.array([-1.0, 0.0, 0.5])
    level = (0.0, 0.0, 0.0, 1.0)
    assert beam_angles_in_base(level, angles) == pytest.approx(angles)
    yawed = (0.0, 0.0, math.sin(0.25), math.cos(0.25))  # laser turned 0.5 rad left
    assert beam_angles_in_base(yawed, angles) == pytest.approx(angles + 0.5)
    upside_down = (1.0, 0.0, 0.0, 0.0)  # rolled 180 deg: beams sweep the other way
    assert beam_angles_in_base(upside_down, angles) == pytest.approx(-angles)
    with pytest.raises(ValueError):
        beam_angles_in_base((0.0, 0.0, 0.0, 0.0), angles)
