"""The elevator's actuator groups (Modi, Bachmann & Misra 1993, secs. 4, 5.3), in one place.

The model's linear analysis (linear_report.py) reports each set's controllability, and the
model carries them (`Elevator.input_sets`) to the LQR in tether_control, which designs for one
set and reads them from the model it is handed (that package never imports this one). Each set
lists its input channels in the column order of the B it selects.
"""

from __future__ import annotations

__all__ = ["INPUT_SETS"]

INPUT_SETS: dict[str, tuple[str, ...]] = {
    "thruster": ("T_alpha_N", "T_gamma_N", "M_psi_Nm"),
    "offset_thruster": ("F_x_N", "T_gamma_N", "M_psi_Nm"),
    "hybrid": ("T_alpha_N", "T_gamma_N", "M_psi_Nm", "F_x_N"),
}
