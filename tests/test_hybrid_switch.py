"""Hybrid switch (Modi et al. 1993, sec. 5.3.2): switches once, says so, no jump."""

import numpy as np
import pytest

from tether_base.controller import Command
from tether_control.hybrid_switch import HybridSwitch, HybridSwitchParams
from tether_base.errors import ParameterError

CH = ("T_alpha_N", "T_gamma_N", "M_psi_Nm", "F_x_N")
THRUSTER = Command(CH, np.array([-10.0, 1.0, 2.0, 0.0]), np.zeros(4, bool), "thruster")
OFFSET = Command(CH, np.array([0.0, 3.0, 1.0, 5.0]), np.zeros(4, bool), "offset_thruster")


def test_switches_once_with_an_event_and_blends_continuously():
    sw = HybridSwitch(HybridSwitchParams(threshold_l1_m=100.0, tether_length_m=1000.0,
                                         blend_time_s=60.0))
    outputs, events = [], []
    # in to 50 m, and back out again
    l1 = np.concatenate([np.linspace(300, 50, 251), np.linspace(50, 200, 151)])
    for t, length in enumerate(l1):
        cmd, ev = sw.select(float(t), float(length), THRUSTER, OFFSET)
        outputs.append(cmd.values)
        events += [(t, e.kind) for e in ev]
    outputs = np.array(outputs)
    assert [k for _, k in events] == ["switch"]  # once, and latched when l1 grows again
    t_switch = events[0][0]
    assert l1[t_switch] < 100.0 <= l1[t_switch - 1]
    np.testing.assert_array_equal(outputs[t_switch - 1], THRUSTER.values)
    np.testing.assert_allclose(outputs[t_switch + 60], OFFSET.values)
    np.testing.assert_allclose(outputs[-1], OFFSET.values)
    # the largest change between consecutive steps is the blend rate, 1/60 of the difference
    blend_rate = np.abs(OFFSET.values - THRUSTER.values).max() / 60
    assert np.abs(np.diff(outputs, axis=0)).max() == pytest.approx(blend_rate)


def test_plain_switch_without_blend():
    sw = HybridSwitch(HybridSwitchParams(threshold_l1_m=100.0, tether_length_m=1000.0,
                                         blend_time_s=0.0))
    cmd, ev = sw.select(5.0, 99.0, THRUSTER, OFFSET)
    assert ev and cmd.mode == "offset"
    np.testing.assert_array_equal(cmd.values, OFFSET.values)


@pytest.mark.parametrize("threshold", [0.0, -5.0, 1000.0, 2e4])
def test_threshold_outside_the_tether_is_named(threshold):
    with pytest.raises(ParameterError, match=r"controller\.params\.threshold_l1_m.*on the tether"):
        HybridSwitchParams(threshold_l1_m=threshold, tether_length_m=1000.0)


def test_mismatched_channels_refused():
    sw = HybridSwitch(HybridSwitchParams(threshold_l1_m=100.0, tether_length_m=1000.0))
    other = Command(CH[:3], np.zeros(3), np.zeros(3, bool), "x")
    with pytest.raises(ValueError, match="channel names differ"):
        sw.select(0.0, 500.0, THRUSTER, other)
