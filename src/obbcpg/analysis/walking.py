"""The hexapod CPG walking the leg model, without co-simulation (paper Section III.C + docs/legs.md).

The network core (`network`, `simulate`) gives each leg's flexor and extensor outputs per
CPG update; `legs.drive` holds update k's outputs over [k P, (k+1) P), P the update
period, which is the timing of HexapodCpg.fmu's outputs. This is the reference the
co-simulated HexapodCpg + LegDynamics pair is compared with.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core import network
from ..core.legs import LEGS, LegModel, LegParams, LegTrace, drive, load_leg_params
from ..core.params import check_update_period
from ..paths import HEXAPOD, LEG_PARAMS
from ..core.simulate import simulate
from .segments import margin_summary

def cpg_commands(net: network.NetworkModel, preset: str, updates: int) -> tuple[np.ndarray, np.ndarray]:
    """Flexor and extensor outputs (0.0 / 1.0) of updates 0..updates-1, shape (updates, 6), LEGS order."""
    if set(net.legs) != set(LEGS):
        raise ValueError(f"{net.path}: legs {', '.join(net.legs)}: the leg model needs exactly {', '.join(LEGS)}")
    start = net.preset(preset)
    trace = simulate(net.topology, net.reversibilities(start.r_by_group), start.potentials, updates - 1)
    swing, stance = net.leg_arrays(trace.v)
    order = [net.legs.index(leg) for leg in LEGS]
    return swing[:, order].astype(float), stance[:, order].astype(float)


@dataclass(frozen=True)
class Walk:
    """One gait walked: the CPG's commands and the legs' response."""

    gait: str
    update_period: float  #: s per CPG update
    flexor: np.ndarray    #: (updates, 6) CPG flexor outputs
    extensor: np.ndarray  #: (updates, 6) CPG extensor outputs
    trace: LegTrace

    def mean_velocity(self) -> float:
        """Mean body speed (m/s) over the second half of the run (start-up transient left out)."""
        return self.trace.mean_velocity(self.trace.time[-1] / 2)

    def margins(self) -> tuple[float, float, float]:
        """Static stability over the second half: (least margin m, mean margin m, time s with margin < 0)."""
        t, margin = self.trace.time, self.trace.stability_margin
        least, unstable = margin_summary(t, margin, t[-1] / 2, math.inf)
        return least, float(margin[t >= t[-1] / 2].mean()), unstable

    def duty_factor(self) -> float:
        """Fraction of leg-time in stance over the second half of the run."""
        return float(self.trace.contact[self.trace.time >= self.trace.time[-1] / 2].mean())


def walk(gait: str, update_period: float = 0.1, updates: int = 120, params: LegParams | None = None,
         net: network.NetworkModel | None = None, comm_step: float | None = None) -> Walk:
    """Run the network preset `gait` for `updates` updates and drive a fresh leg model with it."""
    update_period = check_update_period(update_period)
    if isinstance(updates, bool) or not isinstance(updates, int) or updates < 2:
        raise ValueError(f"updates = {updates!r}: must be a whole number >= 2")
    net = network.load(HEXAPOD) if net is None else net
    params = load_leg_params(LEG_PARAMS) if params is None else params
    flexor, extensor = cpg_commands(net, gait, updates)
    trace = drive(LegModel(params), flexor, extensor, update_period, comm_step)
    return Walk(gait, update_period, flexor, extensor, trace)
