"""The metrics a campaign collects: the project's (tether_sim.analysis.metrics.compute_metrics,
one definition for every path) plus the integral costs of Abel's gain tuning.

Abel 2006, eqs. 4.28-4.29, tunes the Lyapunov gains by minimising integrals over the run in
the nondimensional time tau = n t (n the mean motion), lambda = r / L, T and F scaled by
m n^2 L (eq. 4.1). The integrals, one metric each, so a cost is a weighted sum of metrics:
    ise_length_nondim  = int (lambda_f - lambda)^2 dtau      (eq. 4.28, first term)
    ise_tension_nondim = int T^2 dtau                        (eq. 4.28, second term)
    ise_theta_rad2     = int theta^2 dtau                    (eq. 4.28, third term; rad^2)
    ise_phi_rad2       = int phi^2 dtau                      (eq. 4.29, first term; rad^2)
    ise_thrust_nondim  = int F^2 dtau                        (eq. 4.29, second term)
States by the trapezoid rule, commands as held (zero-order hold, exact). dumbbell3d runs with a
controller giving target_length_m and reference_length_m only.
Event counts (events_<kind>) are 0 for a run without such an event.
"""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np

from tether_base.errors import ScenarioError
from tether_sim.analysis.metrics import compute_metrics
from tether_sim.analysis.run_data import RunData

__all__ = ["collect_metrics", "check_metric_names", "abel_cost_integrals", "EXTRA_METRICS"]

EXTRA_METRICS = ("ise_length_nondim", "ise_tension_nondim", "ise_theta_rad2", "ise_phi_rad2",
                 "ise_thrust_nondim")
_EVENT_METRIC = re.compile(r"events_[a-z][a-z0-9_]*")


def abel_cost_integrals(data: RunData, scenario, model) -> dict[str, float]:
    """Abel's cost integrals (module docstring); {} where they do not apply."""
    cp = scenario.controller_params or {}
    if data.model != "dumbbell3d" or "target_length_m" not in cp or "reference_length_m" not in cp:
        return {}
    n = 2.0 * math.pi / model.orbit_period_s
    big_l = float(cp["reference_length_m"])
    scale = model.params.subsatellite_mass_kg * n * n * big_l  # m n^2 L, N
    tau = n * data.time_s
    lam = data.coordinate("r") / big_l
    target = float(cp["target_length_m"]) / big_l
    out = {"ise_length_nondim": float(np.trapezoid((lam - target) ** 2, tau)),
           "ise_theta_rad2": float(np.trapezoid(data.coordinate("theta") ** 2, tau)),
           "ise_phi_rad2": float(np.trapezoid(data.coordinate("phi") ** 2, tau))}
    if data.command_values.size:
        # the command answering state k acts until state k + 1 (the last one never acts)
        dtau = np.diff(tau)
        k = data.command_state_index()
        held = np.zeros(k.size)
        inside = (k >= 0) & (k < dtau.size)
        held[inside] = dtau[k[inside]]
        u = data.command_values / scale
        out["ise_tension_nondim"] = float((u[:, 0] ** 2) @ held)
        if u.shape[1] > 1:
            out["ise_thrust_nondim"] = float((u[:, 1] ** 2) @ held)
    return out


def collect_metrics(data: RunData, scenario, model, names) -> dict[str, Any]:
    """The named metrics of one run: numbers (nan where a metric does not apply to it)."""
    every = compute_metrics(data, scenario)
    if any(n in EXTRA_METRICS for n in names):
        every.update(abel_cost_integrals(data, scenario, model))
    out = {}
    for name in names:
        value = every.get(name)
        if value is None and _EVENT_METRIC.fullmatch(name):
            value = 0
        if value is None:
            value = math.nan
        elif isinstance(value, bool):
            value = int(value)
        elif not isinstance(value, (int, float)):
            raise ScenarioError(f"metric {name} is not a number ({type(value).__name__})")
        out[name] = value
    return out


def check_metric_names(spec, scenario) -> None:
    """Every metric of the campaign is one a run of its scenario reports (a short probe run
    of the first case), an event count, or one of EXTRA_METRICS."""
    from tether_sim.inprocess import run_inprocess

    record = run_inprocess(scenario, n_steps=2)
    model = scenario.build_model()
    data = RunData.from_record(record, scenario.source_yaml)
    known = compute_metrics(data, scenario)
    known.update(abel_cost_integrals(data, scenario, model))
    numeric = {k for k, v in known.items() if isinstance(v, (int, float))}
    bad = [m for m in spec.metrics if m not in numeric and not _EVENT_METRIC.fullmatch(m)
           and m not in EXTRA_METRICS]
    if bad:
        raise ScenarioError(f"metrics: unknown metric(s) {bad} for scenario {scenario.name} "
                            f"(model {scenario.model_name}); known: {sorted(numeric)} and "
                            "events_<kind> (a count)")
    unsupported = [m for m in spec.metrics if m in EXTRA_METRICS and m not in known]
    if unsupported:
        raise ScenarioError(f"metrics: {unsupported} need a dumbbell3d scenario whose controller "
                            "gives target_length_m and reference_length_m")
