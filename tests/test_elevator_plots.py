"""Elevator figures in the layout of Modi, Bachmann & Misra 1993
(tether_sim.models.elevator.plots)."""

from dataclasses import replace

import numpy as np
import pytest

from tether_sim.analysis import RunData
from tether_sim.models.elevator.plots import attitude_figure, retrieval_figure
from tether_sim.analysis.plots import write_figures
from tether_sim.inprocess import run_inprocess
from tether_base.scenario import load_scenario


def _run(path, n_steps):
    scenario = load_scenario(path)
    data = RunData.from_record(run_inprocess(scenario, n_steps=n_steps), scenario.source_yaml)
    return scenario, data


@pytest.fixture(scope="module")
def hybrid():
    # 1200 s: past the thruster -> offset switch-over (t = 1053 s, l1 = 80 m in this scenario)
    return _run("config/scenarios/elevator_retrieval_hybrid_1km.yaml", 1200)


def test_hybrid_retrieval_writes_both_figures(hybrid, tmp_path):
    scenario, data = hybrid
    paths = write_figures(data, tmp_path, scenario, "hybrid")
    by_name = {p.name: p for p in paths}
    for name in ("hybrid_attitude.png", "hybrid_retrieval.png"):
        assert by_name[name].exists() and by_name[name].stat().st_size > 10_000


def test_attitude_panels_angles_inputs_offset(hybrid):
    scenario, data = hybrid
    period = scenario.build_model().params.orbit.period_s
    fig = attitude_figure(data, period, "hybrid")
    labels = [ax.get_ylabel() for ax in fig.axes]
    # psi, alpha, gamma; all four inputs are used by the hybrid controller; offset x
    assert len(fig.axes) == 3 + 4 + 1, labels
    assert all("(deg)" in lab for lab in labels[:3])
    assert any("F$_x$" in lab and "(N)" in lab for lab in labels)
    assert any("M$_\\psi$" in lab and "(N m)" in lab for lab in labels)
    assert labels[-1] == "offset x (m)"
    assert fig.axes[-1].get_xlabel() == "time (orbits)"
    assert fig.axes[0].get_xlim()[1] == pytest.approx(1200 / period, rel=0.1)
    # one dashed switch-over line per panel, labelled once
    assert all(len([ln for ln in ax.get_lines() if ln.get_linestyle() == "--"]) == 1
               for ax in fig.axes)
    assert [t.get_text() for t in fig.axes[0].get_legend().get_texts()] == ["switch-over"]


def test_retrieval_panels_and_slack_shading(hybrid):
    scenario, data = hybrid
    # the shading must not hang on whether this scenario happens to go slack: make segment 1
    # slack for one sample and for a short spell, keep segment 2 taut
    tension = data.tension_N.copy()
    tension[:, 1] = np.abs(tension[:, 1]) + 1.0
    tension[:, 0] = np.abs(tension[:, 0]) + 1.0
    tension[100, 0] = tension[200:210, 0] = -1.0
    fig = retrieval_figure(replace(data, tension_N=tension),
                           scenario.build_model().params.orbit.period_s)
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert labels == ["l$_1$ (km)", r"$\dot{l}_1$ (m/s)", "T$_1$ (kN)", "T$_2$ (kN)"]
    assert len(fig.axes[2].patches) == 2 and not fig.axes[3].patches
    assert all(p.get_width() > 0 for p in fig.axes[2].patches)  # a one-sample spell is visible too


def test_stationkeeping_writes_no_retrieval_figure(tmp_path):
    scenario, data = _run("config/scenarios/elevator_stationkeeping_thruster_5km.yaml", 60)
    names = {p.name for p in write_figures(data, tmp_path, scenario, scenario.name)}
    assert f"{scenario.name}_attitude.png" in names
    assert not any(n.endswith("_retrieval.png") for n in names)
    fig = attitude_figure(data, scenario.build_model().params.orbit.period_s, scenario.name)
    # offset locked (no x) and the thruster set: T_alpha, T_gamma, M_psi; F_x all zero is skipped
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert len(fig.axes) == 3 + 3 and not any("F$_x$" in lab for lab in labels), labels
