"""The elevator's actuator groups (Modi, Bachmann & Misra 1993, secs. 4, 5.3), in one place.

Both the elevator LQR (tether_control.lqr, which designs for one set) and the model's linear
analysis (tether_sim.models.elevator_linear_report, which reports each set's controllability)
name them; neither package may import the other, so the table lives here. Each set lists its
input channels in the column order of the B it selects.
"""

from __future__ import annotations

__all__ = ["ELEVATOR_INPUT_SETS"]

ELEVATOR_INPUT_SETS: dict[str, tuple[str, ...]] = {
    "thruster": ("T_alpha_N", "T_gamma_N", "M_psi_Nm"),
    "offset_thruster": ("F_x_N", "T_gamma_N", "M_psi_Nm"),
    "hybrid": ("T_alpha_N", "T_gamma_N", "M_psi_Nm", "F_x_N"),
}
