"""`tethersim linearize` for `elevator`: the attitude dynamics at the scenario's lengths.

The system is the model's own linearization (central differences of the compiled right-hand
side, `Model.linearize`) restricted to the attitude coordinates (psi, alpha, gamma[, x]) and
their rates: l1, l2 are prescribed by the length profile (rigid tether; with an elastic tether
they are held at the point, i.e. their fast axial modes are left out), the true anomaly and the
manoeuvre clock are clocks. Why not the theta form (App. III, `Elevator.theta_form`) the LQR
designs on: the nonlinear model's Jacobian also holds off the stationkeeping point (`--at
initial`) and on an elliptic orbit, and at the stationkeeping point its eigenvalues are then an
independent check of the generated theta form (tests/test_linearize.py).

Scaling, so the relative rank threshold of tether_base.linear_analysis means something:
- time in units of the orbit rate at the point, tau = thetadot t (the paper's true anomaly on a
  circular orbit), rates d/dtau;
- angles in rad; the trolley offset x in units of the tether length l1 + l2 at the point (x
  tilts the segments by about x / l: the A entries between x and the angles are then of the size
  of those between the angles);
- each input in the unit that gives a unit-norm column of B, i.e. the force (torque) whose
  accelerations are one orbit rate squared in the scaled variables (the unit is reported).

Operating point: "equilibrium" (the default) is the local vertical (every angle, the offset and
their rates zero) at the initial state's lengths, length rates, true anomaly and clock: the
stationkeeping scenarios start at rest at their lengths, where this is the relative equilibrium
the paper linearizes about; during a crawl or on an elliptic orbit it is the reference point,
not an equilibrium (the notes say so). "initial" is the scenario's initial state itself.
"""

from __future__ import annotations

import numpy as np

from tether_base.errors import ParameterError
from tether_base.linear_analysis import LinearSystem

__all__ = ["linear_systems", "operating_point"]

def operating_point(model, x0, at: str | None = None) -> tuple[np.ndarray, str]:
    """(state, description) of the point (module docstring)."""
    x0 = np.asarray(x0, float)
    at = at or "equilibrium"
    nc = len(model.coordinate_names)
    n_att = nc - 2
    l1, l2, l1d, l2d = x0[n_att], x0[n_att + 1], x0[nc + n_att], x0[nc + n_att + 1]
    lengths = f"l1 = {l1:g} m, l2 = {l2:g} m"
    if at == "initial":
        return x0, f"initial state ({lengths}, the scenario's angles and rates)"
    if at != "equilibrium":
        raise ParameterError("--at", at, "'equilibrium' or 'initial'")
    x = x0.copy()
    x[:n_att] = 0.0
    x[nc:nc + n_att] = 0.0
    moving = l1d != 0.0 or l2d != 0.0
    elliptic = model.params.orbit.eccentricity > 0
    what = "local vertical at rest" if not (moving or elliptic) else "local vertical"
    if moving:
        what += (f" (lengths moving at {l1d:+g}, {l2d:+g} m/s: a reference point, "
                 "not an equilibrium)")
    if elliptic:
        what += " (elliptic orbit: the point of the initial true anomaly, not an equilibrium)"
    return x, f"{what}, {lengths}"


def linear_systems(model, x0, at: str | None = None) -> list[LinearSystem]:
    """The attitude system at the point (module docstring)."""
    x, where = operating_point(model, x0, at)
    nc = len(model.coordinate_names)
    n_att = nc - 2
    idx = list(range(n_att)) + list(range(nc, nc + n_att))
    a_si, b_si = model.linearize(x, np.zeros(len(model.input_names)))
    a_si, b_si = a_si[np.ix_(idx, idx)], b_si[idx]
    _, _, w = model.observe(x)
    length = float(x[n_att] + x[n_att + 1])
    size = np.ones(n_att)  # characteristic size of each coordinate (rad or m)
    if model.offset_free:
        size[3] = length
    s = np.diag(np.concatenate((1 / size, 1 / (size * w))))
    a = s @ a_si @ np.linalg.inv(s) / w
    b_tau = s @ b_si / w
    norms = np.linalg.norm(b_tau, axis=0)
    unit = np.where(norms > 0, 1 / np.where(norms > 0, norms, 1.0), 1.0)  # N or N m per u_nd
    b = b_tau * unit
    coords = model.coordinate_names[:n_att]
    names = coords + tuple(f"{c}'" for c in coords)
    state_units = tuple("rad" if c != "x" else f"x / {length:g} m" for c in coords) + tuple(
        "rad per rad of orbit (d/dtau)" if c != "x" else f"d/dtau of x / {length:g} m"
        for c in coords)
    input_units = tuple(f"{u.rsplit('_', 1)[0]} / {k:.4g} {'N m' if u.endswith('_Nm') else 'N'}"
                        for u, k in zip(model.input_names, unit))
    # the offset sets need x free (as the controller requires)
    input_sets = {k: v for k, v in model.input_sets.items()
                  if model.offset_free or "F_x_N" not in v}
    output_sets = {"all states": names}
    if model.offset_free:
        output_sets["angles and rates"] = ("psi", "alpha", "gamma", "psi'", "alpha'", "gamma'")
    output_sets["coordinates only (no rates)"] = coords
    for c in coords:
        label = {"psi": "station pitch psi", "x": "offset x"}.get(c, c)
        output_sets[f"{label} and rate"] = (c, f"{c}'")
    notes = ["the model's linearization (central differences of its right-hand side) on the "
             "attitude coordinates; l1, l2 prescribed (held at the point), true anomaly and clock "
             "left out"]
    if model.elastic:
        notes.append("elastic tether: the lengths are held at the point, their axial modes "
                     "left out")
    if not model.offset_free:
        notes.append("offset locked: F_x acts only through its moment on psi; the offset sets "
                     "need offset: free")
    return [LinearSystem(
        model=model.name, label="attitude", operating_point=where, state_names=names,
        input_names=tuple(model.input_names), a=a, b=b,
        time_unit="1/orbit rate (tau = thetadot t)", time_unit_s=1.0 / w, orbit_rate_rad_s=w,
        input_sets=input_sets, output_sets=output_sets, state_units=state_units,
        input_units=input_units, notes=tuple(notes),
        extra={"lengths_m": [float(x[n_att]), float(x[n_att + 1])],
               "length_rates_m_s": [float(x[nc + n_att]), float(x[nc + n_att + 1])],
               "true_anomaly_rad": float(x[2 * nc]),
               "input_unit_si": [float(v) for v in unit]})]
