"""Fault kind `scenarios`: a valid scenario (config/scenarios/*.yaml) mutated at random.

Documented (docs/usage.md "Check and bad input", docs/architecture.md "Validation", tethersim
--help): bad input stops before anything is written, exit code 2, one line `tethersim: error: ...`
naming the file, the field and its allowed range; never a traceback. Each fault writes one bad
scenario (or names a path that is not a scenario file) and runs `tethersim check` and `tethersim
run` on it (over ROS 2 or --inprocess, drawn); both must refuse it that way and leave --out empty.

Mutations (each always invalid, so a refusal is the only right answer):
  value        a number of the scenario replaced by nan, a string, a boolean, a list, a mapping
               or a YAML 1.1 number that is text by YAML 1.2 (1_000, 0b101, 1:20, written
               plain; never numbers); or, for fields that must be > 0
               (FIELDS_POSITIVE), by -1, 0, 1e308 or -1e308
  section      a mapping (run, model, model.params, ...) replaced by a scalar or a list
  missing      a required field removed (FIELDS_REQUIRED)
  unknown      a misspelt key added to a section
  yaml         malformed text: an unclosed bracket, deep nesting, an anchor and alias, an
               alias bomb, a duplicate key, non-UTF-8 bytes, a file over 1 MB, a non-mapping
               document, an empty file
  path         /dev/zero, a directory, a FIFO, a missing file, a 300-character file name, a
               path longer than PATH_MAX
  extreme      a number of initial_state or model.params replaced by 1e300, -1e300, 1e-300 or
               a 400-digit integer (issue 20): refused naming the field; where check accepts
               it (a model.params value, or a tiny initial_state one) a short in-process run
               of it must complete, so check never passes a value the model breaks on
  key          a key that is not text (5, null, 1.5, true) in a section or at the top level:
               refused naming the section
  name         a scenario name of 101, 300 or 5000 characters: refused naming `name`
And one that is valid, so acceptance is the only right answer:
  yaml12       a float written the YAML 1.2 way (1e-9, 659E4, 5e+2, 6.59e6: text by YAML 1.1),
               or run.integrator {rtol: 1e-12, atol: 1E-9} added: `check` exits 0 and says
               what it says of the unchanged scenario
"""

from __future__ import annotations

import math
import os
import re
import random
from decimal import Decimal
from pathlib import Path
from typing import Any

import yaml

from bench.faults_base import FaultContext, Outcome, exit_code_in, no_traceback, one_error_line
from bench.faults_procs import REPO, cli_argv, fault_env, run_bounded

__all__ = ["KIND", "BadScenarios", "build_bad_input", "check_refusal"]

SCENARIO_DIR = REPO / "config" / "scenarios"
CLI_TIMEOUT_S = 60.0

# values that are never a number, whatever the field (docs/architecture.md, "Validation")
NEVER_NUMBERS = {"nan": math.nan, "string": "abc", "boolean": True, "list": [1.0, 2.0],
                 "mapping": {"x": 1.0}, "yaml11_underscore": "1_000", "yaml11_binary": "0b101",
                 "yaml11_sexagesimal": "1:20"}
# numbers by YAML 1.1 only, written plain: text by YAML 1.2, which scenarios follow (1e5, once
# among these, is a float by 1.2)
PLAIN_TEXT = ("yaml11_underscore", "yaml11_binary", "yaml11_sexagesimal")
# values out of range for a field that must be > 0
NOT_POSITIVE = {"minus_one": -1.0, "zero": 0.0, "huge": 1e308, "minus_huge": -1e308}
_NO_HUGE = ("minus_one", "zero", "minus_huge")  # where 1e308 is a legal (if odd) value
# field -> the NOT_POSITIVE values it refuses (from the validation of each field; 1e308 only
# where a node parameter or the run's bounds refuse it)
FIELDS_POSITIVE = {
    **{f"run.{k}": tuple(NOT_POSITIVE) for k in ("control_period_s", "duration_s",
                                                 "duration_orbits", "command_timeout_s",
                                                 "startup_timeout_s")},
    "model.params.subsatellite_mass_kg": tuple(NOT_POSITIVE),
    "model.params.tether_axial_stiffness_N": _NO_HUGE,
    "model.params.tension_max_N": _NO_HUGE,
    "model.params.thrust_max_N": _NO_HUGE,
    "model.params.orbit.semi_major_axis_m": tuple(NOT_POSITIVE),
    "controller.params.target_length_m": tuple(NOT_POSITIVE),
    "controller.params.reference_length_m": tuple(NOT_POSITIVE),
    "controller.params.threshold_l1_m": _NO_HUGE,
    "model.params.tether_length_m": _NO_HUGE,
}
FIELDS_REQUIRED = ("name", "model", "model.name", "run", "run.control_period_s")
SECTIONS = ("model", "model.params", "run", "controller", "initial_state", "record",
            "run.integrator")
YAML_FAULTS = ("unclosed", "deep_nesting", "alias", "alias_bomb", "duplicate_key", "not_utf8",
               "too_large", "not_a_mapping", "empty")
PATH_FAULTS = ("dev_zero", "directory", "fifo", "missing", "long_name", "long_path")
# magnitudes no physical value of a model takes (issue 20 item 5: bounded where it breaks)
EXTREME = {"huge": 1e300, "minus_huge": -1e300, "tiny": 1e-300, "int400": 10 ** 399}
_REFUSED_IN_INITIAL_STATE = ("huge", "minus_huge", "int400")  # beyond a turn, a rate, a speed
# keys YAML reads as something other than text, and the section names the error must give
NOT_TEXT_KEYS = {"int": 5, "null": None, "float": 1.5, "bool": True}
KEY_SECTIONS = ("", "initial_state", "model", "model.params", "run", "controller",
                "controller.params")
NAME_LENGTHS = (101, 300, 5000)  # a name is at most 100 characters (it names the run's files)
YAML12_STYLES = ("e", "E", "e+", "dot_e")
MUTATIONS = {"value": 5, "section": 1, "missing": 1, "unknown": 1, "yaml": 2, "path": 1,
             "extreme": 3, "key": 1, "name": 1, "yaml12": 2}
ACCEPTED = ("yaml12",)  # mutations whose scenario is valid
SHORT_STEPS = 20  # control periods of the in-process run of a value check accepted


# the scenarios mutated, as a fixed list: a draw must not change when a scenario file is added
# (add new ones here; that changes which base later draws of this kind take)
BASES = (
    "deployment.yaml", "deployment_thesis.yaml", "elevator_retrieval_damper_5ms.yaml",
    "elevator_retrieval_hybrid_1km.yaml", "elevator_retrieval_thruster_5ms.yaml",
    "elevator_retrieval_uncontrolled_1ms.yaml", "elevator_retrieval_uncontrolled_5ms.yaml",
    "elevator_stationkeeping_offset_500m.yaml", "elevator_stationkeeping_offset_500m_light.yaml",
    "elevator_stationkeeping_offset_5km.yaml", "elevator_stationkeeping_thruster_500m.yaml",
    "elevator_stationkeeping_thruster_5km.yaml", "retrieval.yaml", "retrieval_thesis.yaml",
    "stationkeeping.yaml", "stationkeeping_thesis.yaml", "platform_transient_uncontrolled.yaml",
)


def _base_files() -> list[str]:
    return list(BASES)


def _float_leaves(data: Any, prefix: str = "") -> list[str]:
    """Dotted paths of every finite float of a parsed scenario (not ints: an integer field
    would refuse 5e2)."""
    return [p for p in _numeric_leaves(data, prefix)
            if isinstance(_get(data, p), float) and math.isfinite(_get(data, p))]


def _numeric_leaves(data: Any, prefix: str = "") -> list[str]:
    """Dotted paths (list items as [i]) of every number of a parsed scenario."""
    out = []
    if isinstance(data, dict):
        for key, value in data.items():
            out += _numeric_leaves(value, f"{prefix}.{key}" if prefix else str(key))
    elif isinstance(data, list):
        for i, value in enumerate(data):
            out += _numeric_leaves(value, f"{prefix}[{i}]")
    elif isinstance(data, (int, float)) and not isinstance(data, bool):
        out.append(prefix)
    return out


def _split(path: str) -> list[str | int]:
    """'expect[0].value' -> ['expect', 0, 'value']."""
    parts: list[str | int] = []
    for piece in path.split("."):
        name, *indices = piece.split("[")
        if name:
            parts.append(name)
        parts += [int(i.rstrip("]")) for i in indices]
    return parts


def _get(data, path: str):
    node = data
    for part in _split(path):
        node = node[part]
    return node


def _has(data, path: str) -> bool:
    try:
        _get(data, path)
        return True
    except (KeyError, IndexError, TypeError):
        return False


def _set(data, path: str, value) -> None:
    *parents, last = _split(path)
    node = data
    for part in parents:
        node = node[part]
    node[last] = value


def _delete(data, path: str) -> None:
    *parents, last = _split(path)
    node = data
    for part in parents:
        node = node[part]
    del node[last]


# ---- drawing ---------------------------------------------------------------------------------

def draw(rng: random.Random) -> dict:
    base = rng.choice(_base_files())
    data = yaml.safe_load((SCENARIO_DIR / base).read_text())
    mutation = rng.choices(list(MUTATIONS), weights=list(MUTATIONS.values()))[0]
    params: dict[str, Any] = {"base": base, "mutation": mutation,
                              "via": rng.choice(["ros", "inprocess"])}
    if mutation == "value":
        positive = [f for f in FIELDS_POSITIVE if _has(data, f)]
        if positive and rng.random() < 0.4:
            params["field"] = rng.choice(positive)
            params["value"] = rng.choice(FIELDS_POSITIVE[params["field"]])
        else:
            params["field"] = rng.choice(_numeric_leaves(data))
            params["value"] = rng.choice(sorted(NEVER_NUMBERS))
    elif mutation == "section":
        # a top-level section may be absent (it is written as the drawn value); a nested one
        # only where its parent exists (run.integrator: run always does)
        params["field"] = rng.choice([s for s in SECTIONS if "." not in s or s == "run.integrator"
                                      or _has(data, s)])
        params["value"] = rng.choice(["string", "list", "number"])
    elif mutation == "missing":
        params["field"] = rng.choice([f for f in FIELDS_REQUIRED if _has(data, f)])
    elif mutation == "unknown":
        params["field"] = rng.choice(["run", "model", "controller", "record", "initial_state", ""])
        params["key"] = rng.choice(["control_perod_s", "durationorbits", "X", "fallbak"])
    elif mutation in ("extreme", "key", "name", "yaml12"):
        params.update(_draw_new_value(rng, mutation, data))
    elif mutation == "yaml":
        params["fault"] = rng.choice(YAML_FAULTS)
        params["position"] = round(rng.random(), 4)  # where in the text (not_utf8)
    else:
        params["fault"] = rng.choice(PATH_FAULTS)
    return params


def _draw_new_value(rng: random.Random, mutation: str, data: dict) -> dict:
    """The parameters of the issue-20 value mutations (extreme, key, name, yaml12)."""
    if mutation == "extreme":
        leaves = [f for f in _numeric_leaves(data)
                  if f.startswith(("initial_state.", "model.params."))]
        return {"field": rng.choice(leaves), "value": rng.choice(sorted(EXTREME))}
    if mutation == "key":
        sections = [s for s in KEY_SECTIONS
                    if not s or (_has(data, s) and isinstance(_get(data, s), dict))]
        return {"field": rng.choice(sections), "key": rng.choice(sorted(NOT_TEXT_KEYS))}
    if mutation == "name":
        return {"length": rng.choice(NAME_LENGTHS)}
    fields = _float_leaves(data) + ([] if _has(data, "run.integrator") else ["run.integrator"])
    return {"field": rng.choice(fields), "style": rng.choice(YAML12_STYLES)}


# ---- building the bad input ----------------------------------------------------------------

_SECTION_VALUES = {"string": "oops", "list": [1, 2], "number": 3.0}


def _mutated_text(params: dict) -> tuple[str | bytes, list[str]]:
    """(file content, what the error line must name besides the file) of a drawn mutation."""
    text = (SCENARIO_DIR / params["base"]).read_text()
    data = yaml.safe_load(text)
    kind = params["mutation"]
    if kind == "value":
        table = NOT_POSITIVE if params["value"] in NOT_POSITIVE else NEVER_NUMBERS
        plain = params["value"] in PLAIN_TEXT  # PyYAML would quote it: written in by hand
        _set(data, params["field"], _SENTINEL.format(0) if plain else table[params["value"]])
        text = yaml.safe_dump(data, sort_keys=False)
        text = text.replace(_SENTINEL.format(0), table[params["value"]]) if plain else text
        # an item of a list of numbers is named by its list ("...constant = [...]")
        return text, [re.sub(r"\[\d+\]$", "", params["field"])]
    if kind == "section":
        field = params["field"]
        if field.count(".") and not _has(data, field.rsplit(".", 1)[0]):
            data[field.split(".")[0]] = {}
        _set(data, field, _SECTION_VALUES[params["value"]])
        return yaml.safe_dump(data, sort_keys=False), [field]
    if kind == "missing":
        _delete(data, params["field"])
        return yaml.safe_dump(data, sort_keys=False), [params["field"]]
    if kind == "unknown":
        section = data if not params["field"] else data.setdefault(params["field"], {})
        section[params["key"]] = 1.0
        return yaml.safe_dump(data, sort_keys=False), [params["key"]]
    if kind in ("extreme", "key", "name", "yaml12"):
        return _new_value_text(data, params)
    return _broken_yaml(text, params)


_SENTINEL = "__yaml12_number_{}__"


def yaml12_text(value: float, style: str) -> str:
    """`value` written as YAML 1.2 reads it and YAML 1.1 does not (no dot, or no exponent
    sign): 6590000.0 -> 659e4 (e), 659E4 (E), 659e+4 (e+), 6.59e6 (dot_e)."""
    _, digits, exponent = Decimal(repr(abs(value))).normalize().as_tuple()
    text = "".join(map(str, digits))
    sign = "-" if math.copysign(1.0, value) < 0 else ""
    if style == "dot_e":
        out = f"{sign}{text[0]}.{text[1:] or '0'}e{exponent + len(text) - 1}"
    else:
        mark = "E" if style == "E" else "e"
        exp = f"{exponent:+d}" if style == "e+" else f"{exponent}"
        out = f"{sign}{text}{mark}{exp}"
    if float(out) != value:
        raise ValueError(f"{out!r} does not read back as {value!r}")
    return out


def _new_value_text(data: dict, params: dict) -> tuple[str, list[str]]:
    kind, field = params["mutation"], params.get("field", "")
    if kind == "extreme":
        _set(data, field, EXTREME[params["value"]])
        return yaml.safe_dump(data, sort_keys=False), [re.sub(r"\[\d+\]$", "", field)]
    if kind == "key":
        section = _get(data, field) if field else data
        section[NOT_TEXT_KEYS[params["key"]]] = 3.0
        return yaml.safe_dump(data, sort_keys=False), [field or "top-level key"]
    if kind == "name":
        data["name"] = "n" * params["length"]
        return yaml.safe_dump(data, sort_keys=False), ["name"]
    numbers = {}
    if field == "run.integrator":
        data["run"]["integrator"] = {"rtol": _SENTINEL.format(0), "atol": _SENTINEL.format(1)}
        numbers = {_SENTINEL.format(0): "1e-12", _SENTINEL.format(1): "1E-9"}
    else:
        numbers = {_SENTINEL.format(0): yaml12_text(_get(data, field), params["style"])}
        _set(data, field, _SENTINEL.format(0))
    text = yaml.safe_dump(data, sort_keys=False)
    for sentinel, number in numbers.items():
        text = text.replace(sentinel, number)
    return text, []


_RUN_LINE = re.compile(r"^run:[ \t]*$", re.M)  # the run: section (not "run:" in a description)


def _broken_yaml(text: str, params: dict) -> tuple[str | bytes, list[str]]:
    fault = params["fault"]
    if fault == "unclosed":
        return _RUN_LINE.sub("run: [", text, count=1), ["malformed YAML"]
    if fault == "deep_nesting":
        return "name: x\nmodel: " + "[" * 3000 + "]" * 3000 + "\n", ["nested deeper"]
    if fault == "alias":
        return _RUN_LINE.sub("run: &r", text, count=1) + "extra: *r\n", ["anchor"]
    if fault == "alias_bomb":
        lines = ["a: &a [x, x, x, x, x, x, x, x, x]"]
        lines += [f"{chr(98 + i)}: &{chr(98 + i)} [" + ", ".join([f"*{chr(97 + i)}"] * 9) + "]"
                  for i in range(9)]
        return "\n".join(lines) + "\n", ["anchor"]
    if fault == "duplicate_key":
        return _RUN_LINE.sub("run:\n  control_period_s: 7.0", text, count=1), ["duplicate key"]
    if fault == "not_utf8":
        raw = text.encode()
        at = int(params["position"] * (len(raw) - 1))
        return raw[:at] + b"\xff\xfe" + raw[at:], ["not UTF-8"]
    if fault == "too_large":
        return text + "#" + "x" * 1_100_000 + "\n", ["1,000,000"]
    if fault == "not_a_mapping":
        return "- name: x\n- model: y\n", ["mapping"]
    if fault == "empty":
        return "", ["mapping"]
    raise ValueError(f"unknown yaml fault {fault!r}")


def build_bad_input(params: dict, folder: Path) -> tuple[str, list[str]]:
    """Write the bad input of a drawn fault under `folder`; (the path to pass, what the error
    line must name besides that path)."""
    folder.mkdir(parents=True, exist_ok=True)
    if params["mutation"] == "path":
        return _bad_path(params["fault"], folder)
    content, needles = _mutated_text(params)
    path = folder / f"bad_{params['base']}"
    (path.write_bytes if isinstance(content, bytes) else path.write_text)(content)
    return str(path), needles


def _bad_path(fault: str, folder: Path) -> tuple[str, list[str]]:
    if fault == "dev_zero":
        return "/dev/zero", ["not a regular file"]
    if fault == "directory":
        return str(folder), ["directory"]
    if fault == "fifo":
        fifo = folder / "fifo.yaml"
        if not fifo.exists():
            os.mkfifo(fifo)
        return str(fifo), ["not a regular file"]
    if fault == "missing":
        return str(folder / "no_such_scenario.yaml"), ["cannot read scenario"]
    if fault == "long_name":
        return str(folder / ("a" * 300 + ".yaml")), ["File name too long"]
    if fault == "long_path":
        return str(folder) + "/" + "/".join(["d" * 200] * 25) + "/s.yaml", ["too long"]
    raise ValueError(f"unknown path fault {fault!r}")


# ---- checking ------------------------------------------------------------------------------

def check_refusal(outcome: Outcome, finished, path: str, needles: list[str], who: str) -> None:
    """Exit 2, one error line naming the file (the CLI shows at most 200 characters of a path)
    and each needle, no traceback."""
    no_traceback(outcome, finished, who)
    exit_code_in(outcome, finished, {2}, who)
    line = one_error_line(finished)
    if not outcome.check(f"{who}: one line 'tethersim: error: ...'", line is not None,
                         finished.stderr.strip()[-400:]):
        return
    shown = path if len(path) <= 200 else path[:200]
    outcome.check(f"{who}: names the file", shown in line, line[:300])
    for needle in needles:
        outcome.check(f"{who}: names {needle!r}", needle in line, line[:300])


# ---- defects found by this kind (issue 9 follow-ups), so the campaign names them -------------

def known_defect(params: dict) -> str:
    """The defect a drawn fault runs into today ('' = none known): the fault still fails, and
    the table says which defect it is. (S2, 1e308 as semi_major_axis_m named no field, was
    fixed while the campaign was built.)"""
    field = params.get("field", "")
    hybrid = params["base"] == "elevator_retrieval_hybrid_1km.yaml"
    if params["mutation"] == "unknown" and field in ("model", "record"):
        return "S1: unknown keys in model: and record: are ignored, not refused"
    if hybrid and field.startswith(("controller.params.offset.", "controller.params.thruster.")):
        return "S3: hybrid sub-controller errors name controller.params.<field>, not its section"
    if hybrid and field == "model.params.tether_length_m":
        return "S4: tether_length_m errors name model.params.length_profile.crawl.tether_length_m"
    return ""


class BadScenarios:
    name = "scenarios"

    def draw(self, rng: random.Random) -> dict:
        return draw(rng)

    def unavailable(self, ctx: FaultContext) -> str:
        return ""

    def known_defect(self, params: dict) -> str:
        # an extreme value check accepted fails for another reason than a field's name: the
        # refusal path names its defect itself (run)
        return "" if params["mutation"] == "extreme" else known_defect(params)

    def run(self, params: dict, ctx: FaultContext, fault_dir: Path, marker: str,
            domain: int) -> Outcome:
        path, needles = build_bad_input(params, fault_dir / "input")
        out = fault_dir / "runs"
        env = fault_env(marker, domain)  # nothing may start; if something does, it is ours
        if params["mutation"] in ACCEPTED:
            return _check_accepted(params, ctx, path, env, fault_dir)
        outcome = Outcome("refused")
        check = run_bounded(cli_argv("check", path), env, fault_dir, "check", CLI_TIMEOUT_S)
        if check.returncode == 0 and _may_be_accepted(params):
            return _check_integrable(params, check, env, fault_dir)
        check_refusal(outcome, check, path, needles, "check")
        if params["mutation"] == "extreme":
            outcome.known_defect = known_defect(params)
        if check.returncode == 0:  # a whole run of what check accepted tells nothing more
            outcome.label = "accepted"
            return outcome
        extra = ["--inprocess"] if params["via"] == "inprocess" else []
        run = run_bounded(cli_argv("run", path, "--out", out, "--quiet", *extra), env, fault_dir,
                          "run", CLI_TIMEOUT_S)
        check_refusal(outcome, run, path, needles, "run")
        left = sorted(p.name for p in out.iterdir()) if out.exists() else []
        outcome.check("run: nothing written to --out", not left, f"{out}: {left}")
        if outcome.failures:
            outcome.label = "accepted" if run.returncode == 0 else "refused badly"
        return outcome


def _may_be_accepted(params: dict) -> bool:
    """An extreme value check may pass: in model.params (a mass of 1e300 kg may integrate
    well), or a tiny one in initial_state (an angle of 1e-300 deg is 0); a huge initial_state
    value never (beyond a turn, a rate, a speed)."""
    if params["mutation"] != "extreme":
        return False
    return (params["field"].startswith("model.params.")
            or params["value"] not in _REFUSED_IN_INITIAL_STATE)


def _check_accepted(params: dict, ctx: FaultContext, path: str, env: dict,
                    fault_dir: Path) -> Outcome:
    """A valid scenario (yaml12): check exits 0 and reports what it reports of the base."""
    outcome = Outcome("accepted")
    check = run_bounded(cli_argv("check", path), env, fault_dir, "check", CLI_TIMEOUT_S)
    no_traceback(outcome, check, "check")
    exit_code_in(outcome, check, {0}, "check of a valid scenario")
    base = ctx.once(f"check stdout {params['base']}", lambda: run_bounded(
        cli_argv("check", SCENARIO_DIR / params["base"]), env, fault_dir, "check-base",
        CLI_TIMEOUT_S).stdout)
    outcome.check("check: reads the numbers as the unchanged scenario's",
                  check.stdout == base, f"{check.stdout.strip()!r} against {base.strip()!r}")
    if outcome.failures:
        outcome.label = "refused" if check.returncode == 2 else "failed"
    return outcome


def _check_integrable(params: dict, check, env: dict, fault_dir: Path) -> Outcome:
    """check passed an extreme value: a short in-process run of it must complete (exit 0),
    else check let through a value the model breaks on."""
    outcome = Outcome("accepted, integrates")
    no_traceback(outcome, check, "check")
    data = yaml.safe_load((SCENARIO_DIR / params["base"]).read_text())
    _set(data, params["field"], EXTREME[params["value"]])
    data["run"].pop("duration_orbits", None)
    data["run"]["duration_s"] = SHORT_STEPS * float(data["run"]["control_period_s"])
    data.pop("expect", None)
    short = fault_dir / "input" / "short.yaml"
    short.write_text(yaml.safe_dump(data, sort_keys=False))
    out = fault_dir / "runs"
    run = run_bounded(cli_argv("run", short, "--inprocess", "--quiet", "--out", out), env,
                      fault_dir, "run-short", CLI_TIMEOUT_S)
    no_traceback(outcome, run, "run of the accepted value")
    if not exit_code_in(outcome, run, {0}, "check accepted it: a short run integrates it"):
        outcome.label = f"accepted, run exit {run.returncode}"
    return outcome


KIND = BadScenarios()
