"""Adding a model and a controller without editing any project file (docs/architecture.md).

A temporary folder outside the project holds a user's toy model as a package, as the project's
own models are (tether_sim/models/<name>/): its dynamics, its own metric and a study (a
`tethersim` subcommand), registered by one entry point (or one line of the built-in table);
beside it a toy PD controller in one file, named by 'module:attribute'. The tests run the
model in process and over ROS 2 (the controller then runs in the generic `scenario_controller`
node) and check the physics, that both paths agree and that the plug's metric and study are
reached through the registry.

The toy model: theta'' = -3 n^2 sin(theta) cos(theta) + M / I (pitch of a rigid dumbbell in the
orbit frame, circular orbit), so small librations oscillate at sqrt(3) n and, without torque,
E = I theta'^2 / 2 + (3/2) I n^2 sin^2(theta) is conserved (both closed forms).
"""

from __future__ import annotations

import math
import sys
import textwrap

import numpy as np
import pytest
import yaml

from tether_sim.inprocess import run_inprocess
from tether_base.scenario import parse_scenario

TOY_PACKAGE = "toy_pitch"  # the model's folder, and its registry name
TOY_CONTROLLER_MODULE = "toy_pd"

TOY_FILES = {
    "toy_pitch/__init__.py": '''
        """A user's own model, outside the TetherSim project: one folder, one entry point."""
        from tether_base.model import ModelPlug


        def _build(params):
            from tether_base.registry import construct
            from toy_pitch.model import Pitch, PitchParams

            return Pitch(construct(PitchParams, params, "model.params"))


        PLUG = ModelPlug(name="toy_pitch", build=_build,
                         metrics="toy_pitch.metrics:pitch_metrics",
                         studies={"toy-period": "toy_pitch.study:add_period_command"})
    ''',
    "toy_pitch/model.py": '''
        import math
        from dataclasses import dataclass

        import numba
        import numpy as np

        from tether_base.controller import ORBIT_RATE_OUTPUT
        from tether_base.model import ModelDefaults, StateSnapshot
        from tether_base.validation import check_fields


        @dataclass(frozen=True)
        class PitchParams:
            mean_motion_rad_s: float = 0.0011
            inertia_kg_m2: float = 2.0e6

            def __post_init__(self):
                check = check_fields(self)
                check.number("mean_motion_rad_s", gt=0, unit="rad/s")
                check.number("inertia_kg_m2", gt=0, unit="kg m^2")


        def small_libration_period_s(mean_motion_rad_s):
            return 2 * math.pi / (math.sqrt(3) * mean_motion_rad_s)


        @numba.njit(cache=False)
        def rhs_kernel(t, x, u, p, xdot):
            n = p[0]
            xdot[0] = x[1]
            xdot[1] = -3.0 * n * n * math.sin(x[0]) * math.cos(x[0]) + u[0] / p[1]
            xdot[2] = n


        @numba.njit(cache=False)
        def observe_kernel(x, p, q, q_dot):
            q[0] = x[0]
            q_dot[0] = x[1]
            return p[0]


        class Pitch(ModelDefaults):
            name = "toy_pitch"
            state_names = ("theta", "theta_dot", "true_anomaly")
            input_names = ("torque_Nm",)
            coordinate_names = ("theta",)
            tether_names = ("tether",)
            output_names = (ORBIT_RATE_OUTPUT,)
            rhs_kernel = staticmethod(rhs_kernel)
            observe_kernel = staticmethod(observe_kernel)

            def __init__(self, params):
                self.params = params
                self.packed = np.array([params.mean_motion_rad_s, params.inertia_kg_m2])

            @property
            def orbit_period_s(self):
                return 2 * math.pi / self.params.mean_motion_rad_s

            def initial_state(self, *, theta_rad=0.0, theta_dot_rad_s=0.0):
                return np.array([theta_rad, theta_dot_rad_s, 0.0])

            def observe(self, x):
                q, q_dot = np.empty(1), np.empty(1)
                return q, q_dot, self.observe_kernel(np.asarray(x, float), self.packed, q, q_dot)

            def tensions(self, x, u):
                return (0.0,)

            def energy(self, x, u=None):
                n, inertia = self.packed
                return (0.5 * inertia * x[1] ** 2 + 1.5 * inertia * n * n * math.sin(x[0]) ** 2,
                        inertia * (x[1] + n))

            def slack_margin(self, x, u):
                return 1.0

            def snapshot(self, step, t, x, u):
                q, q_dot, n = self.observe(x)
                energy, h = self.energy(x, u)
                return StateSnapshot(step=step, time_s=t, model=self.name,
                                     coordinate_names=self.coordinate_names, q=q, q_dot=q_dot,
                                     tether_names=self.tether_names, tension=np.zeros(1),
                                     length=np.ones(1), unstretched_length=np.ones(1),
                                     length_rate=np.zeros(1), orbit_radius=7.0e6,
                                     true_anomaly=float(x[2]), semi_major_axis=7.0e6,
                                     eccentricity=0.0, energy=energy, angular_momentum=h,
                                     output_names=self.output_names, outputs=np.array([n]),
                                     input_names=self.input_names)
    ''',
    "toy_pitch/metrics.py": '''
        import numpy as np

        from toy_pitch.model import small_libration_period_s


        def pitch_metrics(data, scenario, model):
            """The closed-form small-libration period and the run's libration amplitude."""
            return {"small_libration_period_s":
                        small_libration_period_s(model.params.mean_motion_rad_s),
                    "libration_amplitude_deg":
                        float(np.degrees(np.abs(data.coordinate("theta")).max()))}
    ''',
    "toy_pitch/study.py": '''
        def add_period_command(subparsers):
            cmd = subparsers.add_parser("toy-period", help="toy pitch: the small-libration period")
            cmd.add_argument("--mean-motion-rad-s", type=float, default=0.0011, help="orbit rate n")
            cmd.set_defaults(func=run_period)


        def run_period(args):
            from toy_pitch.model import small_libration_period_s

            print("small-libration period "
                  f"{small_libration_period_s(args.mean_motion_rad_s):.6f} s")
            return 0
    ''',
    # what `pip install` of the user's package leaves: its one registry entry, an entry point
    "toy_pitch-0.1.dist-info/METADATA": "Metadata-Version: 2.1\nName: toy-pitch\nVersion: 0.1\n",
    "toy_pitch-0.1.dist-info/entry_points.txt": "[tethersim.models]\ntoy_pitch = toy_pitch:PLUG\n",
    "toy_pd.py": '''
        """A user's own controller, outside the TetherSim project: one file."""
        import numpy as np

        from tether_base.controller import Command, ControllerBase, ORBIT_RATE_OUTPUT
        from tether_base.wiring import ControllerPlug
        from tether_control.nodes.scenario_controller import scenario_controller_node


        class PitchPd(ControllerBase):
            """M = -I (kp theta + kd theta_dot), kp and kd in units of n^2 and n."""
            name = "toy_pd"
            channel_names = ("torque_Nm",)

            def __init__(self, kp, kd, model):
                self.kp, self.kd, self.inertia = float(kp), float(kd), model.params.inertia_kg_m2

            def command(self, observation):  # the Controller protocol (tether_base.controller)
                n = observation.output(ORBIT_RATE_OUTPUT)
                theta, theta_dot = observation.q[0], observation.q_dot[0]
                torque = -self.inertia * (self.kp * n * n * theta + self.kd * n * theta_dot)
                return Command(self.channel_names, np.array([torque]), np.zeros(1, bool), "pd")


        CONTROLLER = ControllerPlug(
            name="toy_pd",
            build=lambda params, model, context: PitchPd(params["kp"], params["kd"], model),
            nodes=lambda params, model, context: [scenario_controller_node("toy_pd")])
    ''',
}


def _scenario(controller: bool, duration_s: float) -> str:
    data = {
        "name": "toy_pitch_run",
        "description": "a user's own model and controller, named by import path",
        "model": {"name": TOY_PACKAGE, "params": {"mean_motion_rad_s": 0.0011}},
        "initial_state": {"theta_deg": 10.0},
        "run": {"duration_s": duration_s, "control_period_s": 1.0},
    }
    if controller:
        data["controller"] = {"name": f"{TOY_CONTROLLER_MODULE}:CONTROLLER",
                              "params": {"kp": 2.0, "kd": 3.0}}
    return yaml.safe_dump(data, sort_keys=False)


def _write_plugins(plugin_dir, entry_point: bool) -> None:
    for name, text in TOY_FILES.items():
        if name.endswith(".dist-info/METADATA") or name.endswith("entry_points.txt"):
            if not entry_point:
                continue
        else:
            text = textwrap.dedent(text)
        path = plugin_dir / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)


def _forget_plugins():
    for name in [m for m in sys.modules if m.split(".")[0] in (TOY_PACKAGE, TOY_CONTROLLER_MODULE)]:
        sys.modules.pop(name)


@pytest.fixture
def toy_module(tmp_path, monkeypatch):
    """The toy plugins importable here and in every node process the runner starts, the model
    registered by its entry point."""
    plugin_dir = tmp_path / "plugins"
    _write_plugins(plugin_dir, entry_point=True)
    monkeypatch.syspath_prepend(str(plugin_dir))
    monkeypatch.setenv("PYTHONPATH", str(plugin_dir))  # the runner passes it on to the nodes
    yield plugin_dir
    _forget_plugins()


def test_toy_model_in_process_follows_the_closed_forms(toy_module):
    n = 0.0011
    period_s = 2 * math.pi / (math.sqrt(3) * n)  # small-libration period, closed form
    scenario = parse_scenario(_scenario(controller=False, duration_s=round(period_s)))
    record = run_inprocess(scenario)
    theta = np.array([s["q"][0] for s in record.states])
    energy = np.array([s["energy"] for s in record.states])
    assert record.states[0]["model"] == "toy_pitch"
    # one libration period later theta is back near its start (10 deg amplitude: the
    # amplitude-dependent period is longer by ~ (1/16) theta0^2 = 0.19 %, closed form)
    assert theta[-1] == pytest.approx(math.radians(10.0), rel=0.01)
    assert theta.min() == pytest.approx(-math.radians(10.0), rel=1e-3)
    assert np.max(np.abs(energy - energy[0])) / energy[0] < 1e-8  # conserved without torque


def _metrics_of_inprocess_run(scenario, tmp_path):
    from tether_sim.analysis import RunData, compute_metrics
    from tether_sim.recording import write_record_log

    log = write_record_log(run_inprocess(scenario), scenario, tmp_path / "run.mcap")
    return compute_metrics(RunData.from_log(log), scenario)


def test_toy_models_metric_comes_through_its_plug(toy_module, tmp_path):
    n = 0.0011
    scenario = parse_scenario(_scenario(controller=False, duration_s=600.0))
    metrics = _metrics_of_inprocess_run(scenario, tmp_path)
    assert metrics["small_libration_period_s"] == pytest.approx(2 * math.pi / (math.sqrt(3) * n),
                                                                rel=1e-12)
    # released at rest at 10 deg: the amplitude is the initial angle (energy conserved)
    assert metrics["libration_amplitude_deg"] == pytest.approx(10.0, rel=1e-9)
    # and the generic ones
    assert metrics["max_abs_theta_deg"] == metrics["libration_amplitude_deg"]


def test_toy_model_registered_by_one_line_of_the_built_in_table(tmp_path, monkeypatch):
    import tether_sim.models

    plugin_dir = tmp_path / "plugins"
    _write_plugins(plugin_dir, entry_point=False)  # no entry point: the table's line only
    monkeypatch.syspath_prepend(str(plugin_dir))
    monkeypatch.setitem(tether_sim.models.MODELS, TOY_PACKAGE, f"{TOY_PACKAGE}:PLUG")
    try:
        scenario = parse_scenario(_scenario(controller=False, duration_s=600.0))
        metrics = _metrics_of_inprocess_run(scenario, tmp_path)
    finally:
        _forget_plugins()
    assert metrics["libration_amplitude_deg"] == pytest.approx(10.0, rel=1e-9)


def test_toy_models_study_is_a_tethersim_command(toy_module, capsys):
    import argparse

    from tether_sim.cli import build_parser, main

    commands = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    assert {"toy-period", "poles", "lqr-study"} <= set(commands.choices)
    assert main(["toy-period", "--mean-motion-rad-s", "0.0011"]) == 0
    shown_s = float(capsys.readouterr().out.split("period")[1].split()[0])
    assert shown_s == pytest.approx(2 * math.pi / (math.sqrt(3) * 0.0011), abs=1e-6)


def test_toy_controller_wires_into_the_generic_node(toy_module):
    scenario = parse_scenario(_scenario(controller=True, duration_s=60.0))
    wiring = scenario.wiring
    assert wiring.node_names == ("recorder", "toy_pd", "sim")
    assert wiring.command_node == "toy_pd"
    assert wiring.node("toy_pd").module == "tether_control.nodes.scenario_controller"
    assert wiring.state_subscribers == ("toy_pd", "recorder")


@pytest.mark.ros
def test_toy_model_and_controller_over_ros_equal_in_process(toy_module, tmp_path, request):
    pytest.importorskip("rclpy")
    from ros_helpers import domain_for

    from tether_sim.analysis import RunData
    from tether_sim.cli import analyze_log
    from tether_sim.ros_runner import run_ros

    n_steps = 300
    scenario_path = tmp_path / "toy.yaml"
    scenario_path.write_text(_scenario(controller=True, duration_s=float(n_steps)))
    result = run_ros(scenario_path, tmp_path / "run", domain_id=domain_for(request.node.nodeid),
                     timeout_s=150, progress=False)
    assert result.ok, (result.exit_codes, result.end_detail, result.log_text("toy_pd")[-2000:],
                       result.log_text("sim")[-2000:])
    assert result.end_kind == "run_complete" and result.steps == n_steps
    reference = run_inprocess(parse_scenario(scenario_path.read_text()))
    data = RunData.from_log(result.mcap_path)
    assert data.model == "toy_pitch" and list(data.step) == list(range(n_steps + 1))
    np.testing.assert_allclose(data.q[:, 0], [s["q"][0] for s in reference.states],
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(data.command_values[:, 0],
                               [c["values"][0] for c in reference.commands], rtol=0, atol=1e-6)
    # the PD law takes energy out: kd = 3 n damps the libration (closed-loop damping ratio
    # kd / (2 sqrt(3 + kp)) = 0.67), so after 300 s (0.33 orbit rad) theta has shrunk
    assert abs(data.q[-1, 0]) < 0.9 * math.radians(10.0)
    # analysis of the log works for a model it has never heard of (generic figures)
    metrics = analyze_log(result.mcap_path, tmp_path / "analysis")["metrics"]
    assert metrics["n_states"] == n_steps + 1
    # the plug's metric
    assert metrics["small_libration_period_s"] == pytest.approx(
        2 * math.pi / (math.sqrt(3) * 0.0011), rel=1e-12)
    assert (tmp_path / "analysis" / "figures" / "time_histories.png").exists()
