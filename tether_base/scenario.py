"""Scenario files (config/scenarios/*.yaml) resolved into a RunSpec: the one reader.

`load_scenario(path)` / `parse_scenario(text)` read, validate and resolve a scenario once into
a `tether_base.run_spec.RunSpec`; nothing else in the project parses scenario YAML.

Layout (every key is checked; unknown keys are errors, so a typo never passes silently):

    name: retrieval                 # [A-Za-z0-9_-]
    description: free text
    model:
      name: <model>                 # a registered model (tether_base.registry)
      params: {...}                 # the model's parameter dataclass fields (SI names)
    initial_state: {theta_deg: 5, phi_deg: 5, r_m: 100000, ...}   # see `initial_state_kwargs`
    impulses: [{time_s: 25000, deltas: {theta_dot: 1e-4}}]         # optional
    controller:
      name: <controller>            # a registered controller
      params: {...}                 # the controller's parameters
    run:
      duration_orbits: 4            # or duration_s
      control_period_s: 1.0
      mode: lockstep                # or free_run (paced by real_time_factor)
      real_time_factor: 0           # free_run only; 0 = as fast as possible, else >= 1e-6
      command_timeout_s: 2.0        # wall time the sim waits for a command in lock-step
      fallback: hold_last           # hold_last | zero | abort
      command_bounds: clip          # clip | reject: a command outside the model's input limits
      startup_timeout_s: 30         # wall time to wait for the controller and recorder
      integrator: {rtol: 1e-10, atol: 1e-10, max_step_s: 10}
      max_steps: 10000000           # at most this many control periods (a bound on the work)
    measurement:                    # optional: the sim's sensors on /tether/measurement
      coordinates: [l, theta]       # measured coordinates, each with its rate
      noise_std: {l: 0.1}           # SI; rate_noise_std too; seed (tether_sim.core.measurement)
    record: {topics: [/clock, /tether/state, /tether/command, /tether/events]}  # a list
                                    # (with a measurement section also the measurement and estimate)
    expect:                         # metrics checked by the test suite, each with its source
      - {metric: time_to_target_orbits, value: 1.5, tolerance: 0.3, source: "Abel 2006, fig. 4.1"}
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path
from typing import Mapping

import numpy as np
import yaml

from tether_base.bounds import Bound, initial_key_bound
from tether_base.errors import ParameterError, ScenarioError
from tether_base.measurement_spec import parse_measurement
from tether_base.registry import build_model
from tether_base.run_identity import new_run_id
from tether_base.run_spec import (Expectation, Impulse, IntegratorSettings, RunSettings,
                                  RunSpec)
from tether_base.scenario_yaml import MAX_SCENARIO_BYTES, load_yaml, read_scenario_text, top_level
from tether_base.validation import (NODE_FLOAT_MAX, NODE_INT_MAX, field_prefix, integer,
                                   is_real, number)
from tether_base.wiring import build_wiring
from tether_msgs_py.topics import COMMAND_TOPIC, ESTIMATE_TOPIC, MEASUREMENT_TOPIC, TOPIC_TYPES

__all__ = ["load_scenario", "parse_scenario", "with_external_controller",
           "initial_state_kwargs", "parse_initial_state", "check_keys"]

_TOP_KEYS = {"name", "description", "model", "initial_state", "impulses", "controller", "run",
             "record", "expect", "measurement"}
_RUN_KEYS = {"duration_orbits", "duration_s", "control_period_s", "mode", "real_time_factor",
             "command_timeout_s", "fallback", "command_bounds", "startup_timeout_s", "integrator",
             "max_steps", "max_fallback_steps"}
_DEFAULT_TOPICS = ["/clock", "/tether/state", "/tether/command", "/tether/events", "/tether/model"]
DEFAULT_MAX_STEPS = 10_000_000  # control periods per run unless run.max_steps says more
MIN_REAL_TIME_FACTOR = 1e-6  # a slower free-run pace than this is a hang, not a run
_KEY_HINT = ("every key of a scenario is a name, text (YAML reads 5, true or null unquoted as "
             "a number, a boolean or null)")


def initial_state_kwargs(spec: dict, bounds: Mapping[str, Bound] | None = None
                         ) -> dict[str, float]:
    """Scenario initial-state keys to model keyword arguments; *_deg keys become *_rad.

    bounds: the model's initial_state_bounds(); each value is checked as written (theta_deg
    against theta_rad's bound in degrees), so the error names the key the file has."""
    out = {}
    for key, value in spec.items():
        field = f"initial_state.{key}"
        if not isinstance(key, str):
            raise ScenarioError(f"initial_state: key {key!r} is not a name: {_KEY_HINT}")
        bound = initial_key_bound(bounds or {}, key)
        if bound is None or not is_real(value):
            value = number(field, value)  # text, a boolean, null: not a number, said first
        if bound is not None:
            value = bound.check(field, value)
        if key.endswith("_deg"):
            out[key[:-4] + "_rad"] = math.radians(value)
        elif key.endswith("_deg_s"):
            out[key[:-6] + "_rad_s"] = math.radians(value)
        else:
            out[key] = float(value)
    return out


def check_keys(node, section: str = "") -> None:
    """ScenarioError naming the section and the key of the first mapping key that is not a
    string (`initial_state: {5: 3}`, a null key): every key of a scenario names something."""
    if isinstance(node, dict):
        for key, value in node.items():
            if not isinstance(key, str):
                raise ScenarioError(f"{section or 'the top level'}: key {key!r} is not a name: "
                                    f"{_KEY_HINT}")
            check_keys(value, f"{section}.{key}" if section else key)
    elif isinstance(node, list):
        for i, item in enumerate(node):
            check_keys(item, f"{section}[{i}]")


def _check_start(model, x0) -> None:
    """Refuse a start past the model's run-ending state event (a pumping tether at or below
    min_length_m, a mass below the Earth's surface): the plant ends a run where the event's
    margin turns from > 0 to <= 0, so a run starting at <= 0 would integrate on past it."""
    u0 = np.zeros(len(model.input_names))
    if model.state_event_margin(x0, u0) > 0:
        return
    _, notes, stop = model.on_state_event(x0, u0)
    if stop:  # an end stop the state rests on (the elevator's trolley) is a start like any
        detail = "; ".join(str(n[1]) for n in notes) or "its state event"
        raise ScenarioError(f"initial_state: the run would end where it starts ({model.name}: "
                            f"{detail})")


def _number(section: dict, key: str, where: str, *, default=None, minimum=None,
            exclusive=True, maximum=None) -> float:
    value = section.get(key, default)
    if value is None:
        raise ScenarioError(f"{where}.{key} is required")
    bound = {} if minimum is None else {"gt" if exclusive else "ge": minimum}
    if maximum is not None:
        bound["le"] = maximum
    unit = "s" if key.endswith("_s") else "orbits" if key.endswith("_orbits") else ""
    return number(f"{where}.{key}", value, unit=unit, **bound)


def _mapping(value, where: str) -> dict:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ScenarioError(f"{where} must be a mapping, got {type(value).__name__}")
    return value


def _parse_run(raw: dict, orbit_period_s: float) -> RunSettings:
    unknown = sorted(set(raw) - _RUN_KEYS)
    if unknown:
        raise ScenarioError(f"run: unknown field(s) {unknown}; known: {sorted(_RUN_KEYS)}")
    # the upper bounds are the sim node's parameter ranges (tether_base.validation)
    period = _number(raw, "control_period_s", "run", minimum=0.0, maximum=NODE_FLOAT_MAX)
    if "duration_s" in raw and "duration_orbits" in raw:
        raise ScenarioError("run: give duration_s or duration_orbits, not both")
    if "duration_orbits" in raw:
        duration = _number(raw, "duration_orbits", "run", minimum=0.0,
                           maximum=float(f"{NODE_FLOAT_MAX / orbit_period_s:.6g}")) * orbit_period_s
    else:
        duration = _number(raw, "duration_s", "run", minimum=0.0, maximum=NODE_FLOAT_MAX)
    max_steps = integer("run.max_steps", raw.get("max_steps", DEFAULT_MAX_STEPS), ge=1,
                        le=NODE_INT_MAX, note="control periods per run")
    steps = duration / period  # a float: 1e12 / 5e-324 is inf, not an int of 10^336 digits
    if not steps <= max_steps:
        key = "duration_orbits" if "duration_orbits" in raw else "duration_s"
        raise ScenarioError(
            f"run.control_period_s = {period:g} s and run.{key} give {steps:.3g} steps: at "
            f"most run.max_steps = {max_steps:,} are allowed (a longer period, a shorter "
            "duration, or a larger run.max_steps)")
    rtf = raw.get("real_time_factor", 0.0)
    if rtf != 0 or isinstance(rtf, bool):
        rtf = number("run.real_time_factor", rtf, ge=MIN_REAL_TIME_FACTOR, le=NODE_FLOAT_MAX,
                     note="sim s per wall s; or 0 = as fast as possible")
    mode = raw.get("mode", "lockstep")
    if mode not in ("lockstep", "free_run"):
        raise ScenarioError(f"run.mode = {mode!r}: must be 'lockstep' or 'free_run'")
    fallback = raw.get("fallback", "hold_last")
    if fallback not in ("hold_last", "zero", "abort"):
        raise ScenarioError(f"run.fallback = {fallback!r}: must be one of hold_last, zero, abort")
    command_bounds = raw.get("command_bounds", "clip")
    if command_bounds not in ("clip", "reject"):
        raise ScenarioError(f"run.command_bounds = {command_bounds!r}: must be clip or reject")
    integ = _mapping(raw.get("integrator"), "run.integrator")
    try:
        integrator = IntegratorSettings(**integ)
    except TypeError as exc:
        raise ScenarioError(f"run.integrator: {exc}") from None
    return RunSettings(
        duration_s=duration,
        control_period_s=period,
        mode=mode,
        real_time_factor=float(rtf),
        command_timeout_s=_number(raw, "command_timeout_s", "run", default=2.0, minimum=0.0,
                                  maximum=NODE_FLOAT_MAX),
        fallback=fallback,
        command_bounds=command_bounds,
        startup_timeout_s=_number(raw, "startup_timeout_s", "run", default=30.0, minimum=0.0,
                                  maximum=NODE_FLOAT_MAX),
        integrator=integrator,
        max_steps=max_steps,
        max_fallback_steps=integer("run.max_fallback_steps", raw.get("max_fallback_steps", 0),
                                   ge=0, le=NODE_INT_MAX,
                                   note="steps on a fallback a complete run may have"),
    )


def _parse_topics(record: dict) -> tuple[str, ...]:
    """record.topics: a non-empty list of the TetherSim topics (or /tether/command/<controller>)."""
    topics = record.get("topics")
    if topics is None:
        return tuple(_DEFAULT_TOPICS)
    allowed = (f"a non-empty list of topic names from {sorted(TOPIC_TYPES)} or "
               f"{COMMAND_TOPIC}/<controller>")
    if not isinstance(topics, list) or not topics:
        raise ParameterError("record.topics", topics, allowed)
    for i, topic in enumerate(topics):
        known = isinstance(topic, str) and (
            topic in TOPIC_TYPES
            or re.fullmatch(re.escape(COMMAND_TOPIC) + r"/[A-Za-z_][A-Za-z0-9_]*", topic))
        if not known:
            raise ParameterError(f"record.topics[{i}]", topic, allowed)
    return tuple(dict.fromkeys(topics))


def _check_node_parameters(scenario: RunSpec) -> None:
    """Every numeric parameter the run's nodes would get within the range a node parameter can
    take (node_runtime.declare), so a node never refuses what `tethersim check` accepted."""
    for node in scenario.wiring.nodes:
        for key, value in node.parameters.items():
            for v in (value if isinstance(value, (list, tuple)) else [value]):
                if isinstance(v, bool) or not isinstance(v, (int, float)):
                    continue
                limit = NODE_INT_MAX if isinstance(v, int) else NODE_FLOAT_MAX
                if -limit <= v <= limit:  # False for nan and inf; exact for any int
                    continue
                allowed = (f"a finite number of magnitude <= {limit:g} (parameter {key!r} "
                           f"of node {node.name!r} takes no more)")
                for section, params in (("controller.params", scenario.controller_params),
                                        ("model.params", scenario.model_params)):
                    if key in (params or {}):
                        raise ParameterError(f"{section}.{key}", params[key], allowed)
                raise ScenarioError(f"node {node.name!r} parameter {key!r} = {v!r}, derived from "
                                    f"the scenario, is not allowed: must be {allowed}; change "
                                    "the scenario values it comes from")


def _parse_expect(raw) -> tuple[Expectation, ...]:
    if raw is None:
        return ()
    if not isinstance(raw, list):
        raise ScenarioError("expect must be a list of {metric, value, tolerance, source}")
    out = []
    for i, item in enumerate(raw):
        where = f"expect[{i}]"
        item = _mapping(item, where)
        unknown = sorted(set(item) - {"metric", "value", "tolerance", "source", "comparison",
                                      "controller"})
        if unknown:
            raise ScenarioError(f"{where}: unknown field(s) {unknown}")
        if not item.get("source"):
            raise ScenarioError(f"{where}.source is required: say where the number comes from")
        comparison = item.get("comparison", "abs")
        if comparison not in ("abs", "max", "min"):
            raise ScenarioError(f"{where}.comparison = {comparison!r}: must be abs, max or min")
        out.append(Expectation(
            metric=str(item.get("metric") or ""),
            value=_number(item, "value", where),
            tolerance=_number(item, "tolerance", where, minimum=0.0, exclusive=False),
            source=str(item["source"]),
            comparison=comparison,
            controller=None if item.get("controller") is None else str(item["controller"]),
        ))
    return tuple(out)


def parse_scenario(text: str, path: str | None = None, run_id: str = "") -> RunSpec:
    """The RunSpec of scenario YAML text (run_id: '' = a new random one); ScenarioError /
    ParameterError name the offending field."""
    where = path or "<scenario>"
    try:
        return _parse_scenario(text, path, where, run_id or new_run_id())
    except (ScenarioError, ParameterError):
        raise
    except (ValueError, TypeError, ArithmeticError, RecursionError, LookupError) as exc:
        # a check some builder lacks: still an error about the file, never a traceback
        raise ScenarioError(f"{where}: invalid scenario: {type(exc).__name__}: "
                            f"{' '.join(str(exc).split())}") from None


def _parse_scenario(text: str, path: str | None, where: str, run_id: str) -> RunSpec:
    if len(text) > MAX_SCENARIO_BYTES:
        raise ScenarioError(f"{where}: the scenario is longer than {MAX_SCENARIO_BYTES:,} "
                            "characters")
    raw = load_yaml(text, where)  # no aliases, no duplicate keys, bounded nesting
    name = top_level(raw, where, "scenario", _TOP_KEYS)
    check_keys(raw)
    model_raw = _mapping(raw.get("model"), "model")
    if "name" not in model_raw:
        raise ScenarioError("model.name is required")
    unknown = sorted(set(model_raw) - {"name", "params"})
    if unknown:  # e.g. a parameter written beside params instead of under it
        raise ScenarioError(f"model: unknown field(s) {unknown}; known: ['name', 'params']")
    model_params = _mapping(model_raw.get("params"), "model.params")
    with field_prefix("model.params"):  # the params dataclasses name fields relative to it
        model = build_model(model_raw["name"], model_params)  # validates the parameters
    initial = _mapping(raw.get("initial_state"), "initial_state")
    initial_si = parse_initial_state(initial, model, model_raw["name"])
    impulses = _parse_impulses(raw.get("impulses") or [], model.state_names)
    controller_raw = _mapping(raw.get("controller"), "controller")
    unknown = sorted(set(controller_raw) - {"name", "params", "node"})
    if unknown:
        raise ScenarioError(f"controller: unknown field(s) {unknown}; "
                            "known: ['name', 'node', 'params']")
    controller_name = controller_raw.get("name")
    controller_params = _mapping(controller_raw.get("params"), "controller.params")
    if "node" in controller_raw:  # `controller: {name: external, node: my_controller}`
        if controller_name != "external" or controller_params:
            raise ScenarioError("controller.node names the node of controller 'external' "
                                "(give name: external and no params)")
        controller_params = {"node_name": controller_raw["node"]}
    run = _parse_run(_mapping(raw.get("run"), "run"), model.orbit_period_s)
    record = _mapping(raw.get("record"), "record")
    unknown = sorted(set(record) - {"topics"})
    if unknown:
        raise ScenarioError(f"record: unknown field(s) {unknown}; known: ['topics']")
    topics = _parse_topics(record)
    scenario = RunSpec(
        name=name,
        description=str(raw.get("description") or ""),
        model_name=model_raw["name"],
        model_params=model_params,
        initial_state=initial,
        initial_state_si=initial_si,
        impulses=impulses,
        controller_name=controller_name,
        controller_params=controller_params,
        run=run,
        record_topics=topics,
        expect=_parse_expect(raw.get("expect")),
        source_yaml=text,
        path=path,
        run_id=run_id,
    )
    # the controller is built once here, so its errors show before anything runs
    plug = scenario.controller_plug
    controller = None
    if plug is not None and plug.build is not None:
        controller = plug.build(dict(controller_params), model, scenario.wiring_context())
    # the controller's estimator says what it measures; the section says it too, or agrees
    wanted = None if controller is None else controller.measured_coordinates
    measurement = parse_measurement(raw.get("measurement"), model.coordinate_names, wanted)
    if measurement is not None:
        if "topics" not in record:  # the default log keeps what output feedback saw
            topics = topics + tuple(t for t in (MEASUREMENT_TOPIC, ESTIMATE_TOPIC)
                                    if t not in topics)
        scenario = dataclasses.replace(scenario, measurement=measurement, record_topics=topics)
    scenario = dataclasses.replace(scenario, wiring=build_wiring(scenario, model))
    _check_node_parameters(scenario)
    return scenario


def parse_initial_state(initial: dict, model, model_name: str) -> dict[str, float]:
    """The model's initial_state keyword arguments of the section, every key known, in its
    bound and the start before the model's run-ending event (also the campaign's fast path,
    which replaces a parsed scenario's initial_state: tether_sim.campaign.run_case)."""
    initial_si = initial_state_kwargs(initial, model.initial_state_bounds())
    known = model.initial_state_keys()  # the list docs/scenario_keys.md shows
    unknown = sorted(set(initial_si) - set(known))
    if unknown:  # named as the file has it (theta_deg, not the theta_rad it became)
        given = next(k for k in initial if k in (unknown[0], unknown[0][:-4] + "_deg",
                                                 unknown[0][:-6] + "_deg_s"))
        raise ParameterError(f"initial_state.{given}", initial[given],
                             f"a key of {model_name}'s initial state: {sorted(known)} "
                             "(_deg for _rad; docs/scenario_keys.md)")
    missing = [k for k, default in known.items() if default == "required" and k not in initial_si]
    if missing:
        raise ScenarioError(f"initial_state.{missing[0]} is required for {model_name}")
    try:
        _check_start(model, model.initial_state(**initial_si))
    except TypeError as exc:
        raise ScenarioError(f"initial_state: {exc}") from None
    return initial_si


def _parse_impulses(raw, state_names) -> tuple[Impulse, ...]:
    if not isinstance(raw, list):
        raise ScenarioError(f"impulses must be a list of {{time_s, deltas}}, "
                            f"got {type(raw).__name__}")
    impulses = []
    for i, imp in enumerate(raw):
        imp = _mapping(imp, f"impulses[{i}]")
        deltas = _mapping(imp.get("deltas"), f"impulses[{i}].deltas")
        unknown = sorted(set(map(str, deltas)) - set(state_names))
        if unknown:
            raise ParameterError("impulses.deltas", unknown, f"names of states {list(state_names)}")
        impulses.append(Impulse(_number(imp, "time_s", f"impulses[{i}]", minimum=0.0,
                                        exclusive=False),
                                {str(k): number(f"impulses[{i}].deltas.{k}", v)
                                 for k, v in deltas.items()}))
    return tuple(impulses)


def with_external_controller(scenario: RunSpec, node_name: str) -> RunSpec:
    """The scenario with its controller replaced by `external` node `node_name`.

    Its expectations stay, each marked as belonging to the scenario's own controller, so the
    analysis of the new run reports them as not applicable instead of grading a controller
    that did not run. The text records what was replaced (it is embedded in the log).
    """
    data = load_yaml(scenario.source_yaml, scenario.path or scenario.name)
    original = scenario.controller_name or "none"
    data["controller"] = {"name": "external", "node": node_name}
    for item in data.get("expect") or []:
        if isinstance(item, dict):
            item.setdefault("controller", original)
    text = (f"# tethersim run --controller-node {node_name}: controller {original!r} of "
            f"{scenario.path or scenario.name} replaced by the external node\n"
            + yaml.safe_dump(data, sort_keys=False))
    return parse_scenario(text, scenario.path, scenario.run_id)


def load_scenario(path: str | Path, run_id: str = "") -> RunSpec:
    """The RunSpec of a scenario file: a regular UTF-8 file of at most MAX_SCENARIO_BYTES."""
    return parse_scenario(read_scenario_text(path), str(path), run_id)
