"""The resolved run spec: a scenario read, validated and resolved once, as plain data.

`tether_base.scenario.load_scenario` turns a scenario file into a `RunSpec` (defaults filled
in, durations in seconds, angles in radians, the wiring decided, a run id made). Every node
of a run, the in-process loop and every campaign case take the spec; the runner writes it to
the run folder as `run_spec.json` and hands the nodes its path, so no process reads the
scenario YAML again. Building from a spec never re-validates it: the spec is trusted data
made by the one resolver (a hand-edited spec file is the user's responsibility).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tether_base.errors import ScenarioError
from tether_base.validation import check_fields
from tether_base.wiring import NodeSpec, RunWiring

__all__ = ["RunSpec", "RunSettings", "Expectation", "Impulse", "IntegratorSettings",
           "MeasurementSpec", "RUN_SPEC_FILE", "SPEC_FORMAT"]

RUN_SPEC_FILE = "run_spec.json"  # its name in a run folder
SPEC_FORMAT = 1  # bumped when a field changes meaning; read() refuses other formats


@dataclass(frozen=True)
class IntegratorSettings:
    """Tolerances and step limits of the compiled Dormand-Prince stepper."""

    rtol: float = 1e-10
    atol: float = 1e-10
    max_step_s: float = 10.0
    max_steps_per_period: int = 100_000

    def __post_init__(self):
        c = check_fields(self, "run.integrator.")
        c.number("rtol", "atol", gt=0)
        c.number("max_step_s", gt=0, unit="s")
        c.integer("max_steps_per_period", gt=0)


@dataclass(frozen=True)
class Impulse:
    """A velocity jump applied at the first control-step boundary at or after `time_s`."""

    time_s: float
    deltas: dict[str, float]  # state name -> increment (SI), e.g. {"theta_dot": 1e-4}


@dataclass(frozen=True)
class MeasurementSpec:
    """The sim's sensors (tether_sim.core.measurement.Sensor)."""

    coordinates: tuple[str, ...]
    noise_std: tuple[float, ...]       # per coordinate, its SI unit
    rate_noise_std: tuple[float, ...]  # per coordinate rate
    seed: int = 1

    @property
    def noiseless(self) -> bool:
        return not any(self.noise_std) and not any(self.rate_noise_std)


@dataclass(frozen=True)
class Expectation:
    metric: str
    value: float
    tolerance: float
    source: str
    comparison: str = "abs"  # abs: |m - v| <= tol; max: m <= v + tol; min: m >= v - tol
    # the controller whose run the number describes (None: the scenario's own); a run by
    # another controller (e.g. `tethersim run --controller-node`) reports it as not applicable
    controller: str | None = None


@dataclass(frozen=True)
class RunSettings:
    duration_s: float
    control_period_s: float
    mode: str = "lockstep"
    real_time_factor: float = 0.0
    command_timeout_s: float = 2.0
    fallback: str = "hold_last"
    command_bounds: str = "clip"  # outside Model.input_limits: clip, or reject (the fallback)
    startup_timeout_s: float = 30.0
    integrator: IntegratorSettings = field(default_factory=IntegratorSettings)
    max_steps: int = 10_000_000
    max_fallback_steps: int = 0  # steps on a fallback a complete run may have (else degraded)

    @property
    def n_steps(self) -> int:
        """Number of control periods integrated (states 0..n_steps are published)."""
        return int(math.ceil(self.duration_s / self.control_period_s - 1e-9))


@dataclass(frozen=True)
class RunSpec:
    """One run, resolved (see the module docstring). SI units throughout."""

    name: str
    description: str
    model_name: str
    model_params: dict[str, Any]
    initial_state: dict[str, float]  # as the scenario wrote it (e.g. theta_deg)
    initial_state_si: dict[str, float]  # the model's keyword arguments (theta_rad)
    impulses: tuple[Impulse, ...]
    controller_name: str | None
    controller_params: dict[str, Any]
    run: RunSettings
    record_topics: tuple[str, ...]
    expect: tuple[Expectation, ...]
    source_yaml: str  # the scenario text it was resolved from (embedded in every log)
    path: str | None = None  # the scenario file, when it came from one
    measurement: MeasurementSpec | None = None  # None: no /tether/measurement
    wiring: RunWiring | None = None  # the nodes of a run over ROS 2
    run_id: str = ""  # stamped on every message of the run

    @property
    def external_node(self) -> str | None:
        """The node of your own that controls the run (`controller: external`), else None."""
        if self.controller_name != "external" or self.wiring is None:
            return None
        return self.wiring.command_node or None

    @property
    def run_label(self) -> str:
        """What names the run's folder and figures: the scenario's name, and the node that
        controlled it when that is not the scenario's own controller (a scenario named for
        its LQR run by your node must not read as the LQR's run)."""
        node = self.external_node
        return f"{self.name}-by-{node}" if node else self.name

    # ---- what builders read ------------------------------------------------------------
    def build_model(self):
        from tether_base.registry import build_model

        return build_model(self.model_name, self.model_params)

    @property
    def controller_plug(self):
        """The ControllerPlug of controller.name (None when uncontrolled)."""
        if self.controller_name is None:
            return None
        from tether_base.registry import controller_plug

        return controller_plug(self.controller_name)

    def build_controller(self, model=None):
        """The pure controller for the in-process loop and the generic node (None when
        uncontrolled)."""
        plug = self.controller_plug
        if plug is None:
            return None
        if plug.build is None:
            raise ScenarioError(f"controller.name = {self.controller_name!r} runs only as ROS 2 "
                                "nodes: run the scenario over ROS 2, not in process")
        return plug.build(dict(self.controller_params or {}), model or self.build_model(),
                          self.wiring_context())

    def wiring_context(self):
        from tether_base.wiring import WiringContext

        return WiringContext(control_period_s=float(self.run.control_period_s))

    def with_run_id(self, run_id: str) -> "RunSpec":
        return dataclasses.replace(self, run_id=run_id)

    # ---- plain data --------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        data = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        data["impulses"] = [dataclasses.asdict(i) for i in self.impulses]
        data["run"] = dataclasses.asdict(self.run)
        data["expect"] = [dataclasses.asdict(e) for e in self.expect]
        data["record_topics"] = list(self.record_topics)
        data["measurement"] = (None if self.measurement is None
                               else dataclasses.asdict(self.measurement))
        data["wiring"] = None if self.wiring is None else self.wiring.to_dict()
        return {"format": SPEC_FORMAT, **data}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "RunSpec":
        data = dict(data)
        if data.pop("format", None) != SPEC_FORMAT:
            raise ScenarioError(f"not a TetherSim run spec of format {SPEC_FORMAT}")
        run = dict(data["run"])
        run["integrator"] = IntegratorSettings(**run["integrator"])
        data["run"] = RunSettings(**run)
        data["impulses"] = tuple(Impulse(**i) for i in data["impulses"])
        data["expect"] = tuple(Expectation(**e) for e in data["expect"])
        data["record_topics"] = tuple(data["record_topics"])
        m = data.get("measurement")
        data["measurement"] = None if m is None else MeasurementSpec(
            tuple(m["coordinates"]), tuple(m["noise_std"]), tuple(m["rate_noise_std"]),
            int(m["seed"]))
        w = data.get("wiring")
        data["wiring"] = None if w is None else _wiring_from_dict(w)
        return cls(**data)

    def write(self, path: str | os.PathLike) -> Path:
        """The spec as JSON at `path` (written whole, then renamed: never half a file)."""
        path = Path(path)
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(json.dumps(self.to_dict(), indent=1, allow_nan=True) + "\n")
        os.replace(tmp, path)
        return path

    @classmethod
    def read(cls, path: str | os.PathLike) -> "RunSpec":
        """The spec a runner wrote; ScenarioError naming the file when it is not one."""
        try:
            return cls.from_dict(json.loads(Path(path).read_text()))
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ScenarioError(f"cannot read run spec {path}: {exc}") from None


def _wiring_from_dict(w: dict[str, Any]) -> RunWiring:
    nodes = tuple(NodeSpec(name=n["name"], package=n["package"], executable=n["executable"],
                           module=n["module"], parameters=dict(n["parameters"]),
                           publishes=tuple(n["publishes"]), subscribes=tuple(n["subscribes"]))
                  for n in w["nodes"])
    return RunWiring(scenario_name=w["scenario_name"], nodes=nodes,
                     command_node=w["command_node"],
                     state_subscribers=tuple(w["state_subscribers"]))
