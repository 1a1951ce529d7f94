"""The scenario's `measurement` section: which coordinates the sim measures, and how noisily.

    measurement:
      coordinates: [l, theta, phi, psi]   # measured coordinates, each with its rate
      noise_std: {l: 0.1, theta: 1.0e-3}  # white Gaussian noise, SI units of the coordinate
      rate_noise_std: {l: 1.0e-4}         # on the rates (m/s, rad/s); missing = 0 (exact)
      seed: 1                             # of the noise (numpy PCG64): runs are repeatable

`coordinates` may be left out when the controller says what it measures (an estimator's
`measured_coordinates`); given, it must agree. The sensor itself is
tether_sim.core.measurement.Sensor.
"""

from __future__ import annotations

from tether_base.errors import ScenarioError
from tether_base.run_spec import MeasurementSpec
from tether_base.validation import integer, number

__all__ = ["parse_measurement"]

_KEYS = {"coordinates", "noise_std", "rate_noise_std", "seed"}


def parse_measurement(raw, coordinate_names, wanted=None) -> MeasurementSpec | None:
    """The `measurement` section (None when absent and nobody wants one).

    wanted: the coordinates the controller measures (None: it takes the state).

    Raises:
        ScenarioError / ParameterError naming the field: unknown keys or coordinates, negative
            or non-finite noise, a coordinate list that disagrees with the controller's.
    """
    if raw is None and wanted is None:
        return None
    raw = {} if raw is None else raw
    if not isinstance(raw, dict):
        raise ScenarioError(f"measurement must be a mapping, got {type(raw).__name__}")
    unknown = sorted(set(raw) - _KEYS)
    if unknown:
        raise ScenarioError(f"measurement: unknown field(s) {unknown}; known: {sorted(_KEYS)}")
    names = list(coordinate_names)
    coords = raw.get("coordinates", list(wanted) if wanted is not None else None)
    if coords is None:
        raise ScenarioError(f"measurement.coordinates is required (a list of {names})")
    if (not isinstance(coords, list | tuple) or not coords
            or not all(isinstance(c, str) for c in coords) or len(set(coords)) != len(coords)):
        raise ScenarioError(f"measurement.coordinates = {coords!r}: must be a non-empty list of "
                            f"distinct coordinates of the model, from {names}")
    bad = [c for c in coords if c not in names]
    if bad:
        raise ScenarioError(f"measurement.coordinates: {bad} not coordinates of the model {names}")
    if wanted is not None and tuple(coords) != tuple(wanted):
        raise ScenarioError(f"measurement.coordinates = {list(coords)} but the controller's "
                            f"estimator measures {list(wanted)} (controller.params.estimator."
                            "measured_coordinates): give one list, or the same")

    def stds(key: str, unit: str) -> tuple[float, ...]:
        table = raw.get(key) or {}
        if not isinstance(table, dict):
            raise ScenarioError(f"measurement.{key} must be a mapping coordinate -> std")
        extra = sorted(set(table) - set(coords))
        if extra:
            raise ScenarioError(f"measurement.{key}: {extra} are not measured coordinates "
                                f"{list(coords)}")
        return tuple(number(f"measurement.{key}.{c}", table.get(c, 0.0), ge=0, le=1e6, unit=unit)
                     for c in coords)

    return MeasurementSpec(coordinates=tuple(coords),
                           noise_std=stds("noise_std", "(m or rad)"),
                           rate_noise_std=stds("rate_noise_std", "(m/s or rad/s)"),
                           seed=integer("measurement.seed", raw.get("seed", 1), ge=0, le=2**63 - 1))
