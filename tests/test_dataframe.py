"""RunData as pandas tables (tether_sim.analysis.dataframe) and `tethersim export`."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tether_sim import cli
from tether_sim.analysis import RunData
from tether_sim.analysis.dataframe import MissingExtraError, coordinate_columns, write_table
from tether_sim.inprocess import run_inprocess
from tether_sim.recording import write_record_log
from tether_base.scenario import load_scenario

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = REPO / "config" / "scenarios"


def _run(name: str, n_steps: int):
    scenario = load_scenario(SCENARIOS / name)
    return scenario, run_inprocess(scenario, n_steps=n_steps)


@pytest.fixture(scope="module")
def retrieval_log(tmp_path_factory) -> Path:
    """dumbbell3d retrieval (Lyapunov controller), 40 steps, logged as in-process runs are."""
    scenario, record = _run("retrieval.yaml", 40)
    return write_record_log(record, scenario, tmp_path_factory.mktemp("log") / "retrieval.mcap")


@pytest.fixture(scope="module")
def retrieval(retrieval_log) -> RunData:
    return RunData.from_log(retrieval_log)


@pytest.fixture(scope="module")
def elevator() -> RunData:
    """Elevator with the offset x free (six coordinates, two tethers, four command channels)."""
    scenario, record = _run("elevator_stationkeeping_offset_500m.yaml", 15)
    return RunData.from_record(record, scenario.source_yaml)


def test_one_row_per_step_with_the_documented_columns(retrieval):
    data = retrieval
    df = data.to_dataframe()
    assert len(df) == data.step.size == 41
    assert list(df.columns) == [
        "step", "time_s", "theta_rad", "phi_rad", "r_m", "theta_dot_rad_s", "phi_dot_rad_s",
        "r_dot_m_s", "tension_tether_N", "length_tether_m", "unstretched_length_tether_m",
        "energy_J", "angular_momentum_kg_m2_s", "orbit_rate_rad_s", "subsatellite_altitude_m",
        "mode", "command_node", "answers", "cmd_tension_N", "cmd_thrust_out_of_plane_N",
        "cmd_tension_N_saturated", "cmd_thrust_out_of_plane_N_saturated",
        "applied_tension_N", "applied_thrust_out_of_plane_N", "applied_command_step",
        "command_age_steps"]
    np.testing.assert_array_equal(df["step"], data.step)
    np.testing.assert_array_equal(df["time_s"], data.time_s)
    for name in data.coordinate_names:
        col, rate = coordinate_columns(name)
        np.testing.assert_array_equal(df[col], data.coordinate(name))
        np.testing.assert_array_equal(df[rate], data.rate(name))
    np.testing.assert_array_equal(df["r_m"], data.coordinate("r"))
    np.testing.assert_array_equal(df["tension_tether_N"], data.tension_N[:, 0])
    np.testing.assert_array_equal(df["length_tether_m"], data.length_m[:, 0])
    np.testing.assert_array_equal(df["unstretched_length_tether_m"],
                                  data.unstretched_length_m[:, 0])
    np.testing.assert_array_equal(df["energy_J"], data.energy_J)
    np.testing.assert_array_equal(df["angular_momentum_kg_m2_s"], data.angular_momentum)
    for name in data.output_names:
        np.testing.assert_array_equal(df[name], data.output(name))
    assert df.attrs["model"] == "dumbbell3d"


def test_command_k_is_on_row_k(retrieval):
    data = retrieval
    df = data.to_dataframe()
    np.testing.assert_array_equal(data.command_step, data.step)  # one command per state here
    assert df["cmd_tension_N"].abs().max() > 0  # a real command, not a column of zeros
    for channel in data.command_channels:
        np.testing.assert_array_equal(df[f"cmd_{channel}"], data.channel(channel))
        np.testing.assert_array_equal(df[f"cmd_{channel}_saturated"].to_numpy(bool),
                                      data.command_saturated[
                                          :, data.command_channels.index(channel)])
    assert list(df["mode"]) == data.command_modes


def test_commands_are_joined_on_step_not_by_position(retrieval):
    """Commands out of order, one missing (step 3), two for step 5: the first in the log is
    shown (a lock-step sim integrates the first answer of a step, the later one is stale;
    issue 19: a controller answering twice had every row paired with its second answer)."""
    data = retrieval
    k = np.array([7, 6, 5, 4, 2, 1, 0, 5])
    values = data.command_values[k].copy()
    values[2] = [-1.0, -2.0]  # step 5's first answer; its second (last in k) is stale
    modes = [data.command_modes[i] for i in k[:-1]] + ["late"]
    modes[2] = "first"
    shuffled = dataclasses.replace(
        data, command_step=data.command_step[k], command_values=values,
        command_saturated=data.command_saturated[k], command_modes=modes)
    df = shuffled.to_dataframe()
    assert len(df) == data.step.size
    np.testing.assert_array_equal(df["step"], data.step)
    for row in (0, 1, 2, 4, 6, 7):
        assert df.loc[row, "cmd_tension_N"] == data.command_values[row, 0]
        assert df.loc[row, "mode"] == "retrieve"
    assert df.loc[5, "cmd_tension_N"] == -1.0 and df.loc[5, "cmd_thrust_out_of_plane_N"] == -2.0
    assert df.loc[5, "mode"] == "first" and df.loc[5, "answers"] == 2
    assert list(df.loc[[0, 1, 2, 3, 4], "answers"]) == [1, 1, 1, 0, 1]
    for row in [3] + list(range(8, data.step.size)):  # no command for these steps
        assert np.isnan(df.loc[row, "cmd_tension_N"]) and pd.isna(df.loc[row, "mode"])
        assert pd.isna(df.loc[row, "cmd_tension_N_saturated"])


def test_the_integrated_node_s_answer_is_shown_when_another_node_answered_first(retrieval):
    """Issue 19: the recorder keeps every command of the run with its publisher. A node the
    sim does not take commands from ('rogue') answers step 2 before the controller: the row
    shows the controller's answer (the one integrated), names its node, and counts both."""
    data = retrieval
    k = np.array([0, 1, 2, 2, 3])
    values = data.command_values[k].copy()
    values[2] = [-9.0, -9.0]  # the rogue's, first in the log
    publishers = ("lyapunov_controller", "lyapunov_controller", "rogue", "lyapunov_controller",
                  "lyapunov_controller")
    both = dataclasses.replace(
        data, command_step=data.command_step[k], command_values=values,
        command_saturated=data.command_saturated[k],
        command_modes=[data.command_modes[i] for i in k], command_publisher=publishers,
        integrated_node="lyapunov_controller")
    df = both.to_dataframe()
    assert df.loc[2, "cmd_tension_N"] == data.command_values[2, 0]
    assert df.loc[2, "command_node"] == "lyapunov_controller" and df.loc[2, "answers"] == 2
    # a step only another node answered shows no command: the sim integrated none of it
    only_rogue = dataclasses.replace(both, command_publisher=publishers[:3] + (
        "rogue", "lyapunov_controller")).to_dataframe()
    assert np.isnan(only_rogue.loc[2, "cmd_tension_N"]) and only_rogue.loc[2, "answers"] == 2
    assert pd.isna(only_rogue.loc[2, "command_node"])
    assert only_rogue.loc[3, "command_node"] == "lyapunov_controller"
    # without the record (an in-process log) the first in the log is shown, its node unknown
    unknown = dataclasses.replace(both, command_publisher=(), integrated_node="").to_dataframe()
    assert unknown.loc[2, "cmd_tension_N"] == -9.0 and pd.isna(unknown.loc[2, "command_node"])


def test_elevator_lengths_in_m_angles_in_rad(elevator):
    data = elevator
    assert data.coordinate_names == ("psi", "alpha", "gamma", "x", "l1", "l2")
    df = data.to_dataframe()
    assert len(df) == data.step.size == 16
    expected = ["psi_rad", "alpha_rad", "gamma_rad", "x_m", "l1_m", "l2_m", "psi_dot_rad_s",
                "alpha_dot_rad_s", "gamma_dot_rad_s", "x_dot_m_s", "l1_dot_m_s", "l2_dot_m_s",
                "tension_l1_N", "tension_l2_N", "length_l1_m", "length_l2_m",
                "unstretched_length_l1_m", "unstretched_length_l2_m", "energy_J",
                "angular_momentum_kg_m2_s", "orbit_rate_rad_s", "T1_N", "T2_N",
                "elevator_distance_from_station_m", "mode", "cmd_T_alpha_N", "cmd_T_gamma_N",
                "cmd_M_psi_Nm", "cmd_F_x_N"]
    assert [c for c in df.columns if c in expected] == expected
    np.testing.assert_array_equal(df["x_m"], data.coordinate("x"))
    np.testing.assert_array_equal(df["x_dot_m_s"], data.rate("x"))
    np.testing.assert_array_equal(df["l2_m"], data.coordinate("l2"))
    np.testing.assert_array_equal(df["tension_l2_N"], data.tension_N[:, 1])
    np.testing.assert_array_equal(df["T1_N"], data.output("T1_N"))
    assert df["x_m"].abs().max() > 0  # the offset moves in this run
    np.testing.assert_array_equal(df["cmd_F_x_N"], data.channel("F_x_N"))


def test_applied_inputs_are_what_the_sim_integrated_over_each_period(retrieval):
    """applied_<input> on row k is state k+1's applied_inputs (the sim's gate output over
    period k): here nothing was clipped, so it equals the command of row k; NaN on the last
    row, whose command is never integrated."""
    data = retrieval
    df = data.to_dataframe()
    for i, name in enumerate(data.input_names):
        np.testing.assert_array_equal(df[f"applied_{name}"][:-1], data.applied_inputs[1:, i])
        np.testing.assert_array_equal(df[f"applied_{name}"][:-1], df[f"cmd_{name}"][:-1])
        assert np.isnan(df[f"applied_{name}"].iloc[-1])
    assert df["applied_tension_N"].abs().max() > 0
    # lock-step: period k integrated command k, age 0 (TetherState.applied_command_step)
    assert list(df["applied_command_step"][:-1]) == list(data.step[:-1])
    assert (df["command_age_steps"][:-1] == 0).all() and pd.isna(df["command_age_steps"].iloc[-1])


def test_a_clipped_command_shows_what_was_sent_and_what_was_applied(retrieval):
    """A command of 1e12 N (clipped to the 1,000 N limit by the gate): cmd_ says what the
    controller sent, applied_ what the sim integrated (docs/protocol.md, "Commands outside the
    actuators' limits")."""
    applied = retrieval.applied_inputs.copy()
    applied[4, 0] = 1000.0  # what a sim that clipped step 3's command reports in state 4
    values = retrieval.command_values.copy()
    values[3, 0] = 1e12
    df = dataclasses.replace(retrieval, applied_inputs=applied,
                             command_values=values).to_dataframe()
    assert df.loc[3, "cmd_tension_N"] == 1e12 and df.loc[3, "applied_tension_N"] == 1000.0


def test_uncontrolled_run_has_no_command_columns():
    scenario, record = _run("elevator_retrieval_uncontrolled_1ms.yaml", 5)
    df = RunData.from_record(record).to_dataframe()
    assert len(df) == 6
    assert not [c for c in df.columns if c.startswith("cmd_")]
    assert df["mode"].isna().all()


@pytest.mark.parametrize("scenario, columns", [
    # issue 19: platform3d's were l, l_dot (the README promised l_m), multitether's had no
    # units and hub_rotvec_z_dot held the hub's body rate
    ("platform_transient_lqr.yaml", ["l_m", "theta_rad", "gamma_rad", "l_dot_m_s",
                                     "theta_dot_rad_s", "gamma_dot_rad_s"]),
    ("multitether_steady_spin.yaml", ["hub_x_m", "hub_rotvec_z_rad", "collector_1_x_m",
                                      "hub_x_dot_m_s", "hub_omega_z_rad_s",
                                      "collector_1_x_dot_m_s"]),
    ("pumping_mission.yaml", ["r_m", "nu_rad", "theta_rad", "l_m", "nu_dot_rad_s", "l_dot_m_s"]),
])
def test_every_model_s_columns_carry_the_units_of_its_own_table(scenario, columns, tmp_path):
    """The units come from the model (its description on /tether/model, in the log), for
    every shipped model, through a written log as a user reads it."""
    spec, record = _run(scenario, 3)
    data = RunData.from_log(write_record_log(record, spec, tmp_path / "run.mcap"))
    model = spec.build_model()
    assert data.model_description["coordinate_units"] == list(model.coordinate_units)
    df = data.to_dataframe()
    for column in columns:
        assert column in df.columns, sorted(df.columns)
    assert not [c for c in df.columns[:2 + 2 * len(data.coordinate_names)]
                if c.endswith("_dot") or c in data.coordinate_names], "a column without unit"


def test_the_model_description_says_the_operating_point_and_the_limits(tmp_path):
    """platform3d: the stationkeeping equilibrium (tether_sim.models.platform3d.model
    stationkeeping_equilibrium) and the input limits, as Model.input_limits() gives them."""
    spec, record = _run("platform_transient_lqr.yaml", 2)
    d = RunData.from_log(write_record_log(record, spec, tmp_path / "run.mcap")).model_description
    model = spec.build_model()
    e = model.equilibrium
    np.testing.assert_array_equal(d["operating_point_q"], [e.length_m, e.theta_rad, e.alpha_rad,
                                                           e.phi_rad, e.psi_rad, e.gamma_rad])
    assert d["operating_point_q_dot"] == [0.0] * 6 and d["operating_point_u"] == [0.0] * 4
    values = dict(zip(d["operating_point_value_names"], d["operating_point_values"]))
    assert values["tension_eq_N"] == e.tension_N > 0
    low, high = model.input_limits()
    assert d["input_min"] == list(low) and d["input_max"] == list(high)
    assert d["input_min"][0] == -e.tension_N  # the tension stays >= 0 (docs/protocol.md)


def test_unknown_coordinate_keeps_its_bare_name_and_clashes_are_refused(retrieval):
    assert coordinate_columns("eta") == ("eta", "eta_dot")
    assert coordinate_columns("l1") == ("l1_m", "l1_dot_m_s")
    df = dataclasses.replace(retrieval, coordinate_names=("theta", "eta", "r")).to_dataframe()
    np.testing.assert_array_equal(df["eta"], retrieval.q[:, 1])
    np.testing.assert_array_equal(df["eta_dot"], retrieval.q_dot[:, 1])
    clash = dataclasses.replace(retrieval, output_names=("r_m", "subsatellite_altitude_m"))
    with pytest.raises(ValueError, match="r_m"):
        clash.to_dataframe()


def test_events_dataframe(retrieval):
    ev = retrieval.events_dataframe()
    assert list(ev.columns) == ["step", "time_s", "kind", "source", "detail"]
    assert len(ev) == len(retrieval.events) >= 2
    assert ev.to_dict("records") == [
        {k: e[k] for k in ("step", "time_s", "kind", "source", "detail")} for e in retrieval.events]
    assert ev["kind"].iloc[0] == "run_started" and ev["kind"].iloc[-1] == "run_complete"


def _assert_round_trip(df: pd.DataFrame, back: pd.DataFrame):
    assert list(back.columns) == list(df.columns)
    assert len(back) == len(df)
    for col in df.columns:
        if col in ("mode", "command_node") or col.endswith("_saturated"):
            def cells(series):  # a missing cell is NA in the frame, NaN read back
                return [None if pd.isna(v) else v for v in series.astype(object)]
            assert cells(back[col]) == cells(df[col]), col
        else:
            np.testing.assert_array_equal(back[col].to_numpy(), df[col].to_numpy(), err_msg=col)


def test_csv_round_trips(retrieval, tmp_path):
    df = retrieval.to_dataframe()
    path = write_table(df, tmp_path / "sub" / "run.csv", "csv")
    assert not (tmp_path / "sub" / "run.csv.partial").exists()
    back = pd.read_csv(path)
    _assert_round_trip(df, back)


def test_missing_pandas_names_the_extra(retrieval, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)  # `import pandas` raises ImportError
    with pytest.raises(MissingExtraError, match=r"tethersim\[notebook\]"):
        retrieval.to_dataframe()
    with pytest.raises(ImportError, match="pandas"):
        retrieval.events_dataframe()


def test_cli_export_csv(retrieval_log, retrieval, tmp_path):
    out = tmp_path / "run.csv"
    proc = subprocess.run([sys.executable, "-m", "tether_sim.cli", "export", str(retrieval_log),
                           "--csv", str(out)],
                          cwd=REPO, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "41 steps" in proc.stdout
    _assert_round_trip(retrieval.to_dataframe(), pd.read_csv(out))


def test_cli_export_parquet(retrieval_log, retrieval, tmp_path):
    pytest.importorskip("pyarrow")
    out = tmp_path / "run.parquet"
    assert cli.main(["export", str(retrieval_log), "--parquet", str(out)]) == 0
    pd.testing.assert_frame_equal(pd.read_parquet(out), retrieval.to_dataframe())  # dtypes too


def test_cli_export_parquet_without_pyarrow(retrieval_log, tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "pyarrow", None)
    out = tmp_path / "run.parquet"
    assert cli.main(["export", str(retrieval_log), "--parquet", str(out)]) == 1
    err = capsys.readouterr().err
    assert "pyarrow" in err and "tethersim[parquet]" in err
    assert not out.exists()


def test_cli_export_arguments(retrieval_log, tmp_path, capsys):
    for argv in (["export", str(retrieval_log)],
                 ["export", str(retrieval_log), "--csv", "a.csv", "--parquet", "a.parquet"]):
        with pytest.raises(SystemExit) as exc:
            cli.main(argv)
        assert exc.value.code == 2
    assert cli.main(["export", str(tmp_path / "missing.mcap"),
                     "--csv", str(tmp_path / "a.csv")]) == 2
    assert "missing.mcap" in capsys.readouterr().err
    assert not (tmp_path / "a.csv").exists()
