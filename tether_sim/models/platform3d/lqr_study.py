"""`tethersim lqr-study`: the note's Figs. 2-3 for a platform3d scenario. Re of the least-damped
oscillatory closed-loop mode of each subsystem vs Q = q I, one curve per R = r I (a figure and a
JSON table), with the scenario's own design marked where its weights are multiples of I.
A study of the model (ModelPlug.studies).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from tether_base.errors import ParameterError, ScenarioError
from tether_sim.cli_args import positive_int, positive_number

__all__ = ["add_lqr_study_command", "run_lqr_study"]

SUBSYSTEMS = ("in_plane", "out_of_plane")
# controller params that configure the run's nodes, not the design
_NOT_DESIGN_PARAMS = ("feedback", "estimator", "nodes")


def add_lqr_study_command(subparsers) -> argparse.ArgumentParser:
    stu = subparsers.add_parser("lqr-study",
                                help="platform3d: least-damped closed-loop mode vs the "
                                     "LQR weights Q = q I, R = r I (the note's Figs. 2-3)")
    stu.add_argument("scenario", help="a platform3d scenario YAML file")
    stu.add_argument("--out", default=".", help="folder for the figure and the JSON table")
    stu.add_argument("--q-min", type=positive_number, default=1e-2,
                     help="smallest Q scale (default 0.01)")
    stu.add_argument("--q-max", type=positive_number, default=1e3,
                     help="largest Q scale (default 1000)")
    stu.add_argument("--q-count", type=positive_int, default=41,
                     help="Q scales, log spaced (default 41)")
    stu.add_argument("--r", type=positive_number, nargs="+", default=[0.1, 1.0, 10.0],
                     help="R scales, one curve each (default 0.1 1 10)")
    stu.set_defaults(func=run_lqr_study)
    return stu


def run_lqr_study(args) -> int:
    import numpy as np

    from tether_sim.cli_support import json_safe, load_scenario_naming_file
    from tether_sim.models.platform3d.plots import DPI, weight_study_figure

    scenario = load_scenario_naming_file(args.scenario)
    if scenario.model_name != "platform3d":
        raise ScenarioError(f"lqr-study is the platform3d LQR's study (the note's Figs. 2-3); "
                            f"{args.scenario} has model {scenario.model_name!r}")
    if not (0 < args.q_min < args.q_max) or args.q_count < 2 or any(not r > 0 for r in args.r):
        raise ParameterError("--q-min/--q-max/--q-count/--r",
                             (args.q_min, args.q_max, args.q_count, args.r),
                             "0 < q_min < q_max, q_count >= 2 and every r > 0")
    controller = _scenario_design(scenario)
    q_scales = np.logspace(np.log10(args.q_min), np.log10(args.q_max), args.q_count)
    r_scales = list(args.r)
    real_parts, design, table = {}, {}, {"q_scales": q_scales.tolist(), "r_scales": r_scales}
    for name in SUBSYSTEMS:
        real_parts[name] = controller.weight_study(q_scales, r_scales, name)
        table[name] = real_parts[name].tolist()
        point = _design_point(controller, name)
        if point is not None:
            design[name] = point[0], point[1].real
            table[f"{name}_design"] = {"q_over_r": point[0],
                                       "least_damped": [point[1].real, point[1].imag]}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fig = weight_study_figure(q_scales, r_scales, real_parts, design, scenario.name)
    png = out / f"{scenario.name}_lqr_study.png"
    fig.savefig(png, dpi=DPI)
    (out / f"{scenario.name}_lqr_study.json").write_text(json.dumps(json_safe(table), indent=1))
    _print_table(q_scales, r_scales, real_parts, design)
    print(f"figure: {png}")
    return 0


def _scenario_design(scenario):
    """The platform LQR of the scenario's own weights (the defaults if it has another
    controller), built through the registry: this package does not import tether_control."""
    from tether_base.registry import controller_plug

    own = scenario.controller_params if scenario.controller_name == "platform_lqr" else {}
    params = {k: v for k, v in (own or {}).items() if k not in _NOT_DESIGN_PARAMS}
    return controller_plug("platform_lqr").build(params, scenario.build_model(),
                                                scenario.wiring_context())


def _design_point(controller, subsystem: str):
    """(Q/R, least-damped pole) of the design when its weights are multiples of I, else None:
    only then is it a point of the study's curves (the same poles as Q/R with R = 1)."""
    import numpy as np

    mode = controller.design.least_damped(subsystem)
    q_w = np.asarray(getattr(controller.params, f"{subsystem}_state_weights"), float)
    r_w = np.asarray(getattr(controller.params, f"{subsystem}_input_weights"), float)
    scalar = q_w.ndim == 1 and np.all(q_w == q_w[0]) and r_w.ndim == 1 and np.all(r_w == r_w[0])
    if mode is None or not scalar or not q_w[0] > 0:
        return None
    return float(q_w[0] / r_w[0]), mode


def _print_table(q_scales, r_scales, real_parts: dict, design: dict) -> None:
    print("least-damped oscillatory mode, real part in units of the orbit rate (Q = q I, R = r I)")
    for name in SUBSYSTEMS:
        for r, row in zip(r_scales, real_parts[name]):
            cells = "  ".join(f"{v:+.4f}" for v in row[:: max(1, len(row) // 6)])
            print(f"  {name:<13} R = {r:<6g} q = {q_scales[0]:g} .. {q_scales[-1]:g}: {cells}")
        if name in design:
            print(f"  {name:<13} design (Q/R = {design[name][0]:g}): {design[name][1]:+.4f}")
