"""`tethersim poles`: open-loop poles of the linearised elevator (Modi et al. 1993 sec. 4) for
given lengths and masses, in units of the orbit rate n, and optionally the closed-loop poles of
the default LQR design of an input set. A study of the model (ModelPlug.studies).
"""

from __future__ import annotations

import argparse

from tether_base.errors import ParameterError
from tether_sim.cli_args import positive_number

__all__ = ["add_poles_command", "format_poles", "run_poles"]

# the offset sets need x free (the controller says so); a locked row shows the poles only
_SETS_WITH_OFFSET_LOCKED = ("thruster",)


def add_poles_command(subparsers) -> argparse.ArgumentParser:
    pol = subparsers.add_parser("poles", help="elevator model: linearised poles for given lengths "
                                              "and masses")
    pol.add_argument("--l1-m", type=positive_number, nargs="+", default=[5000.0],
                     help="station-elevator segment(s), m")
    pol.add_argument("--l2-m", type=positive_number, nargs="+", default=[5000.0],
                     help="elevator-platform segment(s), m")
    pol.add_argument("--offset", choices=("locked", "free", "both"), default="both",
                     help="trolley offset x locked, free, or both (default both)")
    pol.add_argument("--elevator-mass-kg", type=positive_number, default=None,
                     help="default: the paper's 5000 kg")
    pol.add_argument("--platform-mass-kg", type=positive_number, default=None,
                     help="default: the paper's 10000 kg")
    pol.add_argument("--input-set", choices=("thruster", "offset_thruster", "hybrid"), default=None,
                     help="also report the default LQR design's closed-loop poles")
    pol.set_defaults(func=run_poles)
    return pol


def format_poles(poles) -> str:
    """Conjugate pairs as re +/- im j (one entry each), real roots alone, by size."""
    import numpy as np

    shown = sorted((z for z in np.asarray(poles) if z.imag >= -1e-12), key=abs)
    return ", ".join(f"{z.real:.4f} ± {z.imag:.4f}j" if z.imag > 1e-9 else f"{z.real:.4f}"
                     for z in shown)


def run_poles(args) -> int:
    from tether_base.registry import controller_plug
    from tether_sim.models.elevator.model import Elevator, ElevatorParams, LengthProfile

    if len(args.l1_m) != len(args.l2_m):
        raise ParameterError("--l2-m", args.l2_m, f"as many values as --l1-m ({len(args.l1_m)})")
    offsets = ("locked", "free") if args.offset == "both" else (args.offset,)
    masses = {"elevator_mass_kg": args.elevator_mass_kg, "platform_mass_kg": args.platform_mass_kg}
    masses = {k: v for k, v in masses.items() if v is not None}
    shown_masses = ", ".join(f"{k} = {v:g}" for k, v in masses.items()) or "paper masses"
    print(f"poles in units of the orbit rate n ({shown_masses})")
    for l1_m, l2_m in zip(args.l1_m, args.l2_m, strict=True):
        for offset in offsets:
            params = ElevatorParams(offset=offset, tether_length_m=l1_m + l2_m,
                                    length_profile=LengthProfile.constant(l1_m, l2_m), **masses)
            model = Elevator(params)
            poles = model.open_loop_poles(l1_m, l2_m)
            unstable = poles.real.max()
            print(f"l1 = {l1_m:g} m, l2 = {l2_m:g} m, offset {offset}: "
                  f"open loop {format_poles(poles)}"
                  + (f"  (unstable root {unstable:.4f})" if unstable > 1e-9 else ""))
            if args.input_set and (offset == "free" or args.input_set in _SETS_WITH_OFFSET_LOCKED):
                _print_lqr_design(controller_plug("lqr"), model, args.input_set, l1_m, l2_m)
    return 0


def _print_lqr_design(lqr_plug, model, input_set: str, l1_m: float, l2_m: float) -> None:
    """The default LQR design of `input_set` at the lengths: its closed loop and the criterion."""
    from tether_base.wiring import WiringContext

    # the LQR's design does not depend on the control period; the scenarios' 1 s is given
    controller = lqr_plug.build({"input_set": input_set}, model,
                                WiringContext(control_period_s=1.0))
    design = controller.redesign([l1_m, l2_m, 0.0, 0.0, 0.0, 0.0])
    verdict = "met" if design.meets_criterion() else "not met"
    print(f"    {input_set} LQR (defaults, h = {controller.params.h:g}): closed loop "
          f"{format_poles(design.closed_loop_poles)}; dominant: "
          f"{format_poles(design.dominant_poles())}; "
          f"criterion (left of -1, within 45 deg) {verdict}")
