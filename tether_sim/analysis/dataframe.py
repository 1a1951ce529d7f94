"""A run as pandas tables, for notebooks and for `tethersim export` (pandas is optional).

`run_dataframe(data)` (`RunData.to_dataframe()`): one row per state step, in log order, columns

    step, time_s                              lock-step counter; simulation time, s
    <coord>_<unit>                            each generalized coordinate, e.g. theta_rad, r_m
    <rate>_<unit>                             its rate, e.g. theta_dot_rad_s, r_dot_m_s; a
                                              body rate where q is a rotation vector
                                              (multitether: hub_omega_z_rad_s)
    tension_<tether>_N                        per tether (TetherState.tether_names)
    length_<tether>_m                         stretched length, per tether
    unstretched_length_<tether>_m             reeled-out natural length, per tether
    energy_J, angular_momentum_kg_m2_s        the model's integrals
    <output>                                  the model's named outputs (names carry units)
    mode                                      mode of the command answering the step
    command_node                              the node that published it (<NA> where the
                                              log does not say: in-process runs)
    answers                                   how many well-formed commands the log holds for
                                              the step, from any node
    cmd_<channel>                             its value per channel (names carry units,
                                              cmd_tension_N)
    cmd_<channel>_saturated                   whether the controller saturated that channel
    applied_<input>                           what the sim integrated over period k, after its
                                              gate (state k+1's applied_inputs; NaN on the
                                              last row): the truth when a command was
                                              clipped, replaced by a fallback or, in free run,
                                              an older step's
    applied_command_step, command_age_steps   the step whose command gave applied_<input>
                                              over period k, and k minus it (0 in lock-step;
                                              older in a free run whose controller lags);
                                              <NA> where no command's input was (fallback)

The units of the coordinates and rates, and the names of the rates, come from the run's model
description (/tether/model in the log: the model's own `coordinate_units` and `rate_names`); a
log without one (older than that topic) falls back to COORDINATE_UNITS by name, and a
coordinate in neither keeps its bare name (`eta`, `eta_dot`). Commands are joined on step: row
k holds the command whose step is the state's step (the one that answered state k and, in
lock-step, was integrated over period k); a step without a command (an uncontrolled run, a lost
command) has NaN values and a missing mode. Of several commands for one step the row shows
the one a lock-step sim integrated: the first in the log from the node the sim took commands
from (the log's command-publisher record, over ROS 2; without it, the first in the log), as the
sim takes the first admitted answer of a step and counts later ones stale. Other nodes'
commands are never shown as the step's (the sim dropped them), only counted: `answers` is the
number of commands the log holds for the step from any node, and `command_node` names the
publisher of the one shown.
`events_dataframe(data)`: one row per event, columns step, time_s, kind, source, detail.
"""

from __future__ import annotations

import importlib
from pathlib import Path

import numpy as np

from tether_base.model_description import KNOWN_COORDINATE_UNITS

__all__ = ["COORDINATE_UNITS", "MissingExtraError", "coordinate_columns", "events_dataframe",
           "require_table_format", "run_dataframe", "write_table"]

#: unit of each known generalized coordinate (its rate's unit is this per second)
COORDINATE_UNITS: dict[str, str] = KNOWN_COORDINATE_UNITS

EVENT_COLUMNS = ("step", "time_s", "kind", "source", "detail")


class MissingExtraError(ImportError):
    """An optional dependency (pandas, pyarrow) is not installed."""


def _require(module: str, what: str, extra: str):
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise MissingExtraError(
            f"{what} needs {module}, an optional dependency of tethersim that is not installed: "
            f"pip install 'tethersim[{extra}]' (or pip install {module})") from exc


def coordinate_columns(name: str) -> tuple[str, str]:
    """The column names of a coordinate and of its rate by the shared table, for logs without a
    model description: ("theta_rad", "theta_dot_rad_s")."""
    unit = COORDINATE_UNITS.get(name)
    if unit is None:
        return name, f"{name}_dot"
    return f"{name}_{unit}", f"{name}_dot_{unit}_s"


def _with_unit(name: str, unit: str) -> str:
    """A column name with its unit as a suffix: ("l", "m") -> "l_m", ("l_dot", "m/s") ->
    "l_dot_m_s"; "" (unknown) leaves the bare name."""
    return f"{name}_{unit.replace('/', '_')}" if unit else name


def _coordinate_columns(data) -> list[tuple[str, str]]:
    """(q column, q_dot column) per coordinate: from the run's model description (the model's
    own units, and what its q_dot holds: a body rate where q is a rotation vector), else by
    the shared table."""
    d = data.model_description
    if d and tuple(d.get("coordinate_names", ())) == tuple(data.coordinate_names):
        return [(_with_unit(c, u), _with_unit(r, ru)) for c, u, r, ru in zip(
            d["coordinate_names"], d["coordinate_units"], d["rate_names"], d["rate_units"])]
    return [coordinate_columns(name) for name in data.coordinate_names]


def run_dataframe(data):
    """One row per state step of a RunData, columns as in the module docstring."""
    pd = _require("pandas", "RunData.to_dataframe", "notebook")
    columns: list[tuple[str, object]] = [("step", data.step), ("time_s", data.time_s)]
    names = _coordinate_columns(data)
    for i, (q_name, _) in enumerate(names):
        columns.append((q_name, data.q[:, i]))
    for i, (_, rate_name) in enumerate(names):
        columns.append((rate_name, data.q_dot[:, i]))
    for prefix, values, unit in (("tension", data.tension_N, "N"), ("length", data.length_m, "m"),
                                 ("unstretched_length", data.unstretched_length_m, "m")):
        for i, tether in enumerate(data.tether_names):
            columns.append((f"{prefix}_{tether}_{unit}", values[:, i]))
    columns += [("energy_J", data.energy_J), ("angular_momentum_kg_m2_s", data.angular_momentum)]
    for i, name in enumerate(data.output_names):
        columns.append((name, data.outputs[:, i]))
    applied = _applied_columns(data)
    names = [n for n, _ in columns] + ["mode", "command_node", "answers"]
    names += [f"cmd_{c}" for c in data.command_channels]
    names += [f"cmd_{c}_saturated" for c in data.command_channels] + list(applied)
    names += ["applied_command_step", "command_age_steps"] if applied else []
    clashes = sorted({n for n in names if names.count(n) > 1})
    if clashes:  # one column would silently replace the other
        raise ValueError(f"column names clash in the {data.model} run: {', '.join(clashes)}")
    frame = pd.DataFrame(dict(columns))

    n_cmd = data.command_step.size
    publishers = list(data.command_publisher) or [None] * n_cmd
    cmd = {"step": data.command_step,
           "mode": pd.array(list(data.command_modes), dtype="string"),
           "command_node": pd.array(publishers, dtype="string")}
    for i, channel in enumerate(data.command_channels):
        cmd[f"cmd_{channel}"] = data.command_values[:n_cmd, i]
    for i, channel in enumerate(data.command_channels):
        cmd[f"cmd_{channel}_saturated"] = pd.array(data.command_saturated[:n_cmd, i],
                                                   dtype="boolean")
    commands = pd.DataFrame(cmd)
    answers = commands.groupby("step").size().rename("answers")
    if data.integrated_node:  # the sim took only this node's: the others are extra answers
        commands = commands[(commands["command_node"] == data.integrated_node).fillna(False)]
    commands = commands.drop_duplicates(subset="step", keep="first")
    commands.insert(3, "answers", 0)  # its place; counted over every node's below
    frame = frame.merge(commands, on="step", how="left", validate="many_to_one", sort=False)
    frame["answers"] = frame["step"].map(answers).fillna(0).astype("Int64")
    if applied:
        applied["step"] = data.step - 1  # state k+1's inputs were integrated over period k
        source = data.applied_command_step
        missing = source < 0  # no command's input: <NA>
        applied["applied_command_step"] = pd.arrays.IntegerArray(source.astype(np.int64),
                                                                 missing)
        applied["command_age_steps"] = pd.arrays.IntegerArray(
            (data.step - 1 - source).astype(np.int64), missing)
        frame = frame.merge(pd.DataFrame(applied), on="step", how="left",
                            validate="many_to_one", sort=False)
    frame.attrs["model"] = data.model
    return frame


def _applied_columns(data) -> dict:
    """applied_<input> -> per state, its applied_inputs (empty for a log without them)."""
    if not data.applied_inputs.size:
        return {}
    return {f"applied_{name}": data.applied_inputs[:, i]
            for i, name in enumerate(data.input_names)}


def events_dataframe(data):
    """One row per event of a RunData: step, time_s, kind, source, detail."""
    pd = _require("pandas", "RunData.events_dataframe", "notebook")
    frame = pd.DataFrame([{k: e[k] for k in EVENT_COLUMNS} for e in data.events],
                         columns=list(EVENT_COLUMNS))
    return frame.astype({"step": "int64", "time_s": "float64"})


def require_table_format(fmt: str) -> None:
    """Raise MissingExtraError now, before any work, if writing `fmt` cannot succeed."""
    if fmt not in ("csv", "parquet"):
        raise ValueError(f"unknown table format {fmt!r} (csv or parquet)")
    what = {"csv": "writing CSV", "parquet": "writing Parquet"}[fmt]
    _require("pandas", what, "notebook")
    if fmt == "parquet":
        _require("pyarrow", what, "parquet")


def write_table(frame, path: str | Path, fmt: str) -> Path:
    """Write a DataFrame as "csv" or "parquet" (no index column), through a temporary file so
    that a failed write leaves no half-written table under the final name; returns the path."""
    require_table_format(fmt)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".partial")
    try:
        if fmt == "csv":
            frame.to_csv(tmp, index=False)
        else:
            frame.to_parquet(tmp, engine="pyarrow", index=False)
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)
    return path
