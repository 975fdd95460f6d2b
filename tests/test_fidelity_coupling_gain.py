"""auto's room for the coupling iterations on a moving bed (coupler/scenes/conveyor/fidelity.py
iterations_for_gain): the gain J = m' v^2 / T of the coupling map leaves 1 - w (1 - J) of the error
per update, so a fast belt needs more updates for the reduction the room of MAX_ITERATIONS gives at
J = 0 (0.3 per update, 4 updates beside the first iteration and one held wall). The scene corpus's
c07 (5.84 m/s, 37 kN, a 0.171 m^2 gravel bed) stopped at 6 iterations with its residual shrinking to
0.5 of itself per update on a skew of its sag that was no noise (docs/scene_corpus.md)."""
import math

import pytest

from coupler.scenes.conveyor import fidelity as cf


def test_a_resting_or_slow_bed_keeps_the_measured_room():
    assert cf.iterations_for_gain(0.0) == cf.MAX_ITERATIONS
    # the seed's quick conveyor at 2 m/s, 10 kN: J = 0.04, less than half an update more
    assert cf.iterations_for_gain(cf.coupling_gain(2.0, 0.07 * 1400.0, 10e3)) == cf.MAX_ITERATIONS
    assert cf.iterations_for_gain(-0.5) == cf.MAX_ITERATIONS  # an overshooting bed is the damped factor's


@pytest.mark.parametrize("gain", [0.1, 0.24, 0.35, 0.53])
def test_the_room_keeps_the_reduction_of_four_updates_at_no_gain(gain):
    """The updates the room leaves reduce the error as four at 0.3 do, to the nearest whole update."""
    n = cf.iterations_for_gain(gain)
    rho = 1.0 - cf.RELAXATION_FACTOR * (1.0 - gain)
    target = cf.UPDATES_AT_NO_GAIN * math.log(1.0 - cf.RELAXATION_FACTOR)
    assert abs((n - 2) * math.log(rho) - target) <= 0.5 * abs(math.log(rho)) + 1e-12, (gain, n)
    assert n > cf.MAX_ITERATIONS


def test_c07_gets_two_more_iterations_and_the_measured_gain_caps_it():
    gain = cf.coupling_gain(5.842, 0.17093 * 1500.0, 37031.4)
    assert gain == pytest.approx(0.236, abs=1e-3)  # 0.29 measured from its residual fields
    assert cf.iterations_for_gain(gain) == 8
    # beyond the largest measured gain the string's prediction overestimates (bending carries part)
    assert cf.iterations_for_gain(2.0) == cf.iterations_for_gain(cf.GAIN_MEASURED_MAX) == 14
