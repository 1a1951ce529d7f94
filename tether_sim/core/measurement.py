"""The sim's sensors: what it publishes on /tether/measurement (pure: no ROS).

The scenario's `measurement` section (tether_base.measurement_spec) says what is measured. A
measurement is a TetherState whose
coordinate_names are the measured coordinates, q and q_dot the noisy values, applied_inputs the
input held over the period that ended at it (an estimator predicts with it), and outputs only
the orbit rate; the tether arrays are empty and the integrals nan (not measured). Step and
stamp are the state's: measurement k is taken of state k.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from tether_base.controller import ORBIT_RATE_OUTPUT
from tether_base.run_spec import MeasurementSpec

__all__ = ["MeasurementSpec", "Sensor"]


class Sensor:
    """measure(snapshot) -> the measurement snapshot of the module docstring."""

    def __init__(self, spec: MeasurementSpec, coordinate_names):
        names = list(coordinate_names)
        self.spec = spec
        self.rows = np.array([names.index(c) for c in spec.coordinates], dtype=np.int64)
        self.std_q = np.array(spec.noise_std, float)
        self.std_rate = np.array(spec.rate_noise_std, float)
        self.rng = np.random.Generator(np.random.PCG64(spec.seed))

    def measure(self, snap):
        q = np.asarray(snap.q, float)[self.rows]
        q_dot = np.asarray(snap.q_dot, float)[self.rows]
        if not self.spec.noiseless:  # draw per step in a fixed order: runs repeat exactly
            q = q + self.std_q * self.rng.standard_normal(q.size)
            q_dot = q_dot + self.std_rate * self.rng.standard_normal(q_dot.size)
        names = list(snap.output_names)
        w = snap.outputs[names.index(ORBIT_RATE_OUTPUT)] if ORBIT_RATE_OUTPUT in names else math.nan
        empty = np.zeros(0)
        return dataclasses.replace(
            snap, coordinate_names=self.spec.coordinates, q=q, q_dot=q_dot, tether_names=(),
            tension=empty, length=empty, unstretched_length=empty, length_rate=empty,
            energy=math.nan, angular_momentum=math.nan, output_names=(ORBIT_RATE_OUTPUT,),
            outputs=np.array([w]))

