"""Sweep grids: lists of scenarios over Scenario fields, law gains, disturbances and seeds.

[`grid`][inertial_dr.sweep.grids.grid] is the Cartesian product over Scenario fields and law gains (a rejected
combination becomes an [`InvalidScenario`][inertial_dr.sweep.grids.InvalidScenario], a failed row of the sweep);
[`sine_disturbances`][inertial_dr.sweep.grids.sine_disturbances] and [`seeded`][inertial_dr.sweep.grids.seeded] build the disturbance and random-seed axes;
[`sine_grid`][inertial_dr.sweep.grids.sine_grid] and [`monte_carlo`][inertial_dr.sweep.grids.monte_carlo] are the ready-made grids of the command line.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, fields, replace

import numpy as np

from inertial_dr.bases.disturbances import Disturbance, RandomSteps, Sine, platform_index
from inertial_dr.control.laws import KinematicLaw
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.sim import Scenario


@dataclass(frozen=True)
class InvalidScenario:
    """A grid point whose parameters Scenario refused; a sweep reports it as a failed row."""

    name: str
    params: dict
    message: str

    def describe(self) -> dict:
        return dict(self.params)


def grid(base: Scenario, **axes: Sequence) -> list[Scenario | InvalidScenario]:
    """Every combination of the given Scenario fields and law gains, e.g.
    ``grid(base, Kc=[0.5, 1, 2], disturbance=sine_disturbances("pan", amps, periods))``.

    An axis named after a field of the base's law (``Kc``, ``sigma_min``) varies the law's gain.
    Each scenario is named after its grid point (``base.name[Kc=0.5,disturbance=2]``). A
    combination that Scenario or the law rejects becomes an [`InvalidScenario`][inertial_dr.sweep.grids.InvalidScenario], so one bad
    value shows up as a failed row of the sweep instead of stopping it.
    """
    names = {f.name for f in fields(Scenario) if f.init}
    law_names = {f.name for f in fields(base.law) if f.init} if base.law is not None else set()
    unknown = sorted(set(axes) - names - law_names)
    if unknown:
        raise ConfigurationError(f"unknown Scenario fields or law gains {unknown}; valid: {sorted(names | law_names)}")
    for key, values in axes.items():
        if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
            raise ConfigurationError(f"grid axis {key!r} must be a sequence of values, got {values!r}")
    keys = list(axes)
    values = [list(axes[k]) for k in keys]
    out = []
    for combo in itertools.product(*(range(len(v)) for v in values)):
        changes = {k: values[i][j] for i, (k, j) in enumerate(zip(keys, combo))}
        label = ",".join(f"{k}={_label(values[i][j], j)}" for i, (k, j) in enumerate(zip(keys, combo)))
        name = f"{base.name}[{label}]"
        gains = {k: changes.pop(k) for k in list(changes) if k in law_names and k not in names}
        try:
            law = {"law": base.law.with_(**gains)} if gains else {}
            out.append(base.with_(**{**changes, **law, "name": name}))  # what base chose by "auto" is chosen again
        except (ConfigurationError, ValueError, TypeError) as exc:
            changes.update(gains)
            params = {**base.describe(), **{k: repr(v) for k, v in changes.items()}, "name": name}
            out.append(InvalidScenario(name, params, f"{type(exc).__name__}: {exc}"))
    return out


def _label(value, index: int) -> str:
    if isinstance(value, (bool, np.bool_)):
        return str(bool(value))
    if isinstance(value, (int, float, np.number)):
        return f"{float(value):g}"
    if isinstance(value, Sine):
        linear = platform_index(value.joint) == 0  # the track, in m; pan and tilt in degrees
        amp = f"{value.amplitude:.4g}m" if linear else f"{math.degrees(value.amplitude):.4g}deg"
        return f"sine {amp}/{value.period_s:g}s"
    if isinstance(value, RandomSteps):
        return f"seed {value.seed}"
    if isinstance(value, KinematicLaw):
        return value.name
    return f"#{index}"


def sine_disturbances(joint, amplitudes: Sequence[float], periods_s: Sequence[float]) -> list[Disturbance]:
    """Sines on one platform joint for every (amplitude, period) pair (amplitude in m or rad)."""
    return [Sine(joint, a, p) for a in amplitudes for p in periods_s]


def seeded(disturbance: RandomSteps, seeds: Iterable[int]) -> list[Disturbance]:
    """The same random disturbance with each seed (Monte-Carlo axis)."""
    if not isinstance(disturbance, RandomSteps):
        raise ConfigurationError(f"seeded() needs a RandomSteps disturbance, got {type(disturbance).__name__}")
    return [replace(disturbance, seed=int(s)) for s in seeds]


# ------------------------------------------------------------------ ready-made grids


def sine_grid(duration_s: float, kc: Sequence[float] = (1.0,), amplitudes_deg: Sequence[float] = (10.0,),
              periods_s: Sequence[float] = (16.0,), joint: str = "pan", rejection: bool = True,
              robot: str = "cart_puma", law: KinematicLaw | None = None, servo_inertia: str = "auto") -> list:
    """Gains × sine amplitude × period on one platform joint (angles in degrees at this edge); the
    law by default the robot's own (``"auto"``)."""
    base = Scenario(duration_s=duration_s, robot=robot, law=(law or "auto") if rejection else None,
                    servo_inertia=servo_inertia, name="sine")
    amps = [math.radians(a) for a in amplitudes_deg]
    kc_axis = {"Kc": [float(k) for k in kc]} if rejection else {}
    return grid(base, **kc_axis, disturbance=sine_disturbances(joint, amps, periods_s))


def monte_carlo(duration_s: float, seeds: Iterable[int], kc: Sequence[float] = (1.0,), joint: str = "pan",
                step_deg: float = 0.5, sample_period_s: float = 0.1, rejection: bool = True,
                robot: str = "cart_puma", law: KinematicLaw | None = None, servo_inertia: str = "auto") -> list:
    """Gains × seeds of the report's random disturbance: a random walk of Unif(±step_deg)
    increments every ``sample_period_s`` on one platform joint; the law by default the robot's
    own (``"auto"``)."""
    base = Scenario(duration_s=duration_s, robot=robot, law=(law or "auto") if rejection else None,
                    servo_inertia=servo_inertia, name="random")
    dist = RandomSteps(joint, "uniform", math.radians(step_deg), sample_period_s, duration_s)
    kc_axis = {"Kc": [float(k) for k in kc]} if rejection else {}
    return grid(base, **kc_axis, disturbance=seeded(dist, seeds))
