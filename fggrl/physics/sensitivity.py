"""How far each tolerance moves the border: one parameter at a time at its bounds, the 50 % crossing's shift.

For every parameter of ``[physics.tolerances]`` the nominal robot is built twice more, with that parameter
alone at its lower and at its upper bound (every link, mass, servo of the robot at once; the others
nominal, no indefiniteness); the same stratified sample of states is stood, and of transitions played, on
the nominal robot and on each of these. The crossing of 50 % is the logistic fit of fggrl.physics.border,
and its shift from the nominal robot's has a paired bootstrap band (the same states resampled for both).
A bound that equals the nominal figure (a backlash, deadband or latency of 0) is the nominal robot itself.

The bounds, as the spec's ranges read (fggrl.physics.spec.Tolerances.ranges):

- links, masses, gains, contact softness, switch force: every one at - and at + its tolerance;
- friction, servo zeros: - and +; the centre of mass: back-left (-x, -y) and front-right (+x, +y);
- the floor's slope at its limit, downhill to the right (+x) and forwards (+y);
- the battery at its low and high voltage; backlash, deadband and latency at 0 and at their limit.
"""

from __future__ import annotations

import dataclasses
import math

from fggrl.physics.border import fitted_border, fitted_shift
from fggrl.physics.compare import compare_states, compare_transitions
from fggrl.physics.spec import Tolerances
from fggrl.physics.variation import NOMINAL, Variation

PARAMETERS = ("link_cm", "mass_pct", "friction", "servo_offset_deg", "backlash_deg", "floor_slope_deg",
              "com_offset_cm", "battery_v", "gain_pct", "deadband_deg", "latency_ms", "contact_softness_pct",
              "switch_force_pct")


def _all(x: float) -> tuple[tuple[float, float, float], ...]:
    return ((x,) * 3,) * 6


def bounds(t: Tolerances, name: str, switches: int = 4) -> tuple[Variation, Variation]:
    """The nominal robot with parameter ``name`` at its lower and at its upper bound."""
    n = NOMINAL
    r = dataclasses.replace
    if name == "link_cm":
        return r(n, link_cm=_all(-t.link_m * 100)), r(n, link_cm=_all(t.link_m * 100))
    if name == "mass_pct":
        return r(n, mass_scale=(1 - t.mass_fraction,) * 19), r(n, mass_scale=(1 + t.mass_fraction,) * 19)
    if name == "friction":
        return r(n, friction=-t.friction), r(n, friction=t.friction)
    if name == "servo_offset_deg":
        return r(n, servo_offset_rad=_all(-t.servo_offset_rad)), r(n, servo_offset_rad=_all(t.servo_offset_rad))
    if name == "backlash_deg":
        return n, r(n, backlash_rad=_all(t.backlash_rad))
    if name == "floor_slope_deg":
        return (r(n, floor_slope_rad=t.floor_slope_rad, floor_direction_rad=0.0),
                r(n, floor_slope_rad=t.floor_slope_rad, floor_direction_rad=math.pi / 2))
    if name == "com_offset_cm":
        c = t.com_offset_m
        return r(n, com_offset_m=(-c, -c)), r(n, com_offset_m=(c, c))
    if name == "battery_v":
        lo, hi = t.battery_v
        return r(n, battery_v=lo), r(n, battery_v=hi)
    if name == "gain_pct":
        return r(n, gain_scale=_all(1 - t.gain_fraction)), r(n, gain_scale=_all(1 + t.gain_fraction))
    if name == "deadband_deg":
        return n, r(n, deadband_rad=_all(t.deadband_rad))
    if name == "latency_ms":
        return n, r(n, latency_s=t.latency_s)
    if name == "contact_softness_pct":
        return r(n, contact_scale=1 - t.contact_softness), r(n, contact_scale=1 + t.contact_softness)
    if name == "switch_force_pct":
        f = t.switch_force_fraction
        return r(n, switch_force_scale=(1 - f,) * switches), r(n, switch_force_scale=(1 + f,) * switches)
    raise ValueError(f"no parameter {name!r}")


BOUND_NAMES = {"floor_slope_deg": ("downhill right", "downhill forwards"),
               "com_offset_cm": ("back-left", "front-right")}


def sensitivity(robot, hw, phys, *, samples: int, transitions: int, v: int = 1, seed: int = 1, deficient=(),
                jobs: int = 1, parameters=PARAMETERS) -> dict:
    """Every parameter's two bounds: the crossing standing still (and walking, with ``transitions``) and its
    shift from the nominal robot's."""
    t = phys.tolerances
    variants: list[Variation] = [NOMINAL]
    where: dict[tuple[str, int], int] = {}
    for name in parameters:
        for k, var in enumerate(bounds(t, name, len(phys.switches_m))):
            if var == NOMINAL:
                where[name, k] = 0
            else:
                where[name, k] = len(variants)
                variants.append(var)
    runs = {"standing": compare_states(robot, hw, phys, samples=samples, seed=seed, deficient=deficient, jobs=jobs,
                                       variations=variants)}
    if transitions:
        runs[f"transitions_v{v}"] = compare_transitions(robot, hw, phys, v=v, samples=transitions, seed=seed,
                                                        deficient=deficient, jobs=jobs, variations=variants)
    ranges = t.ranges()
    out = {"samples": samples, "transitions": transitions, "speed": v, "seed": seed, "deficient": list(deficient),
           "robots": len(variants), "nominal": {}, "parameters": []}
    for what, c in runs.items():
        out["nominal"][what] = fitted_border(c.sample_margins, c.fell_matrix[:1], 0.5, seed)
    for name in parameters:
        row = {"parameter": name, "range": ranges[name], "bounds": []}
        for k in (0, 1):
            i = where[name, k]
            label = BOUND_NAMES.get(name, ("low", "high"))[k]
            value = ranges[name][1] if name == "floor_slope_deg" else ranges[name][k]  # both at the limit's slope
            entry = {"bound": label, "value": value, "nominal": i == 0}
            for what, c in runs.items():
                m = c.sample_margins
                entry[what] = {"crossing": fitted_border(m, c.fell_matrix[i:i + 1], 0.5, seed),
                               "shift": fitted_shift(m, c.fell_matrix[0], c.fell_matrix[i], 0.5, seed),
                               "fell": int(c.fell_matrix[i].sum()), "trials": int(c.fell_matrix.shape[1])}
            row["bounds"].append(entry)
        out["parameters"].append(row)
    return out


__all__ = ["sensitivity", "bounds", "PARAMETERS"]
