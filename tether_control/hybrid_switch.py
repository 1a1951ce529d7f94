"""Hybrid switch: thruster control far from the station, offset control near it.

Modi, Bachmann & Misra 1993, sec. 5.3.2 (Fig. 13): during retrieval the tether-pitch thruster
T_alpha works until the elevator comes near the station (the exponential deceleration phase);
then the offset actuator F_x takes over and T_alpha stops, so no thruster plume reaches the
station. The switch happens once (latched) when l1 first drops below the threshold.

Switching transient: the two commands differ at the switch (T_alpha goes to zero, F_x starts),
and a step in thrust is a step in the elevator's acceleration. The switch therefore crossfades
linearly from the thruster command to the offset command over `blend_time_s` (0 = a plain
switch), which keeps every channel continuous in time; lock-step is unaffected because the
output still answers exactly the state step both inputs answer.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tether_base.controller import ORBIT_RATE_OUTPUT, Command, StateFeedback
from tether_base.events import Event
from tether_base.validation import check_fields

__all__ = ["HybridSwitchParams", "HybridSwitch", "HybridLqrController"]


@dataclass(frozen=True)
class HybridSwitchParams:
    threshold_l1_m: float  # switch when the elevator is closer than this to the station (l1)
    tether_length_m: float  # for validation: the threshold must lie on the tether
    blend_time_s: float = 60.0  # crossfade duration (ours; the paper does not describe one)

    def __post_init__(self):
        c = check_fields(self, "controller.params.")
        c.number("tether_length_m", gt=0, unit="m")
        c.number("threshold_l1_m", gt=0, lt=self.tether_length_m, unit="m", note="on the tether")
        c.number("blend_time_s", ge=0, unit="s")


class HybridSwitch:
    """Pure selection logic shared by the in-process hybrid controller and the switch node."""

    def __init__(self, params: HybridSwitchParams):
        self.params = params
        self.switch_time_s: float | None = None

    @property
    def switched(self) -> bool:
        return self.switch_time_s is not None

    def weight(self, time_s: float) -> float:
        """Share of the offset command in the output: 0 before the switch, 1 after the blend."""
        if self.switch_time_s is None:
            return 0.0
        if self.params.blend_time_s == 0:
            return 1.0
        return min(1.0, max(0.0, (time_s - self.switch_time_s) / self.params.blend_time_s))

    def select(self, time_s: float, l1_m: float, thruster: Command, offset: Command):
        """(command, events): the switch Event when it latches at this state."""
        if tuple(thruster.channel_names) != tuple(offset.channel_names):
            raise ValueError(f"channel names differ: {thruster.channel_names} "
                             f"vs {offset.channel_names}")
        events = self.advance(time_s, l1_m)
        w = self.weight(time_s)
        values = ((1.0 - w) * np.asarray(thruster.values, float)
                  + w * np.asarray(offset.values, float))
        saturated = np.asarray(thruster.saturated if w < 0.5 else offset.saturated, bool)
        return Command(tuple(thruster.channel_names), values, saturated, self.mode(w)), events

    def advance(self, time_s: float, l1_m: float) -> tuple:
        """Latch the switch when l1 first drops below the threshold; its event, else ()."""
        if self.switch_time_s is None and l1_m < self.params.threshold_l1_m:
            self.switch_time_s = float(time_s)
            return (Event("switch", f"thruster -> offset control at l1 = {l1_m:.1f} m "
                          f"(threshold {self.params.threshold_l1_m:g} m), blending over "
                          f"{self.params.blend_time_s:g} s", ("l1_m", "time_s"),
                          (float(l1_m), float(time_s))),)
        return ()

    @staticmethod
    def mode(w: float) -> str:
        return "thruster" if w == 0.0 else ("offset" if w == 1.0 else "blend")


class HybridLqrController(StateFeedback):
    """In-process hybrid control: a thruster-set and an offset-set LQR controller, one switch.

    The ROS set-up runs the same three pieces as separate nodes (two lqr_controller nodes and
    the hybrid_switch node); this class is the one-process equivalent for batch runs.
    """

    name = "hybrid_switch"  # as the switch node names its commands and events

    def __init__(self, switch: HybridSwitchParams, thruster, offset, model):
        self.switch = HybridSwitch(switch)
        self.thruster = thruster
        self.offset = offset
        self.channel_names = tuple(model.input_names)
        self._l1_index = list(model.coordinate_names).index("l1")
        # select() checks this per command; here both controllers are fixed: check once
        for c in (thruster, offset):
            if tuple(c.channel_names) != self.channel_names:
                raise ValueError(f"channel names differ: {c.channel_names} vs {self.channel_names}")
        self._n = len(self.channel_names)
        # per channel, (index in the thruster set's u, in the offset set's u); a set's length
        # indexes the 0.0 appended to its u (a channel outside the set)
        where = [{c: i for i, c in enumerate(ctrl._cols)} for ctrl in (thruster, offset)]
        self._pairs = [(where[0].get(c, len(thruster._cols)), where[1].get(c, len(offset._cols)))
                       for c in range(self._n)]
        self._out_names = None  # output names of the last observation and the orbit rate's index
        self._rate_index = None

    def command(self, observation) -> Command:
        # StateFeedback.command, with the orbit rate's index kept while the output names repeat
        names = observation.output_names
        if names != self._out_names:
            self._rate_index = (list(names).index(ORBIT_RATE_OUTPUT)
                                if ORBIT_RATE_OUTPUT in names else None)
            self._out_names = names
        if self._rate_index is None:
            rate = observation.output(ORBIT_RATE_OUTPUT)  # raises the KeyError naming the outputs
        else:
            rate = float(observation.outputs[self._rate_index])
        return self.command_at(observation.q, observation.q_dot, rate, time_s=observation.time_s)

    def command_at(self, q, q_dot, orbit_rate_rad_s: float, time_s: float | None = None) -> Command:
        # the two laws on their input sets (no Command each) and HybridSwitch.select's blend
        # in float arithmetic: (1 - w) a + w b per channel, the roundings numpy makes on arrays
        u_t, s_t = self.thruster.set_command(q, q_dot, orbit_rate_rad_s, time_s=time_s)
        u_o, s_o = self.offset.set_command(q, q_dot, orbit_rate_rad_s, time_s=time_s)
        t = 0.0 if time_s is None else time_s
        events = self.switch.advance(t, float(q[self._l1_index]))
        w = self.switch.weight(t)
        a = 1.0 - w
        thr, off = u_t.tolist(), u_o.tolist()
        thr.append(0.0)
        off.append(0.0)
        values = np.array([a * thr[i] + w * off[j] for i, j in self._pairs])
        ctrl, sat_set = (self.thruster, s_t) if w < 0.5 else (self.offset, s_o)
        saturated = np.zeros(self._n, dtype=bool)
        if sat_set is not None:
            saturated[ctrl._put] = sat_set
        return Command(self.channel_names, values, saturated, self.switch.mode(w), events)
