"""A robot's default study (its robot file's ``[scenario]`` table), run by ``adsmc run``:
a sinusoidal reference about ``home`` on every joint, and a plant that carries what the
controllers' model does not know (payload, friction, torque limits)."""

from __future__ import annotations

import numpy as np

from .controllers import ADSMC, ClassicSMC, ComputedTorque
from .disturbances import Friction
from .simulate import simulate
from .trajectories import Sinusoid

__all__ = ["CONTROLLERS", "run_scenario", "scenario_setup", "scenario_table"]

#: the controllers by their CLI names, each with its default (paper) gains
CONTROLLERS = {"adsmc": ADSMC, "smc": ClassicSMC, "ctc": ComputedTorque}


def scenario_setup(robot):
    """The robot file's default study: (reference, plant, friction, torque_limit, duration,
    description of what the plant has that the model has not)."""
    scenario = getattr(robot, "scenario", {})
    reference = Sinusoid(robot.home, scenario.get("amplitude", 0.3), scenario.get("frequency", 0.25), robot=robot)
    plant, notes = robot, []
    if "payload_mass" in scenario:
        plant = robot.with_payload(scenario["payload_mass"], scenario.get("payload_frame"))
        notes.append(f"{scenario['payload_mass']:g} kg payload at {scenario.get('payload_frame', 'the last frame')}")
    friction = None
    if "viscous" in scenario or "coulomb" in scenario:
        friction = Friction.of(plant, scenario.get("viscous", 0.0), scenario.get("coulomb", 0.0))
        notes.append(f"friction viscous {scenario.get('viscous', 0.0)} N·m·s/rad, Coulomb {scenario.get('coulomb', 0.0)} N·m")
    torque_limit = scenario.get("torque_limit")
    if torque_limit is not None:
        notes.append("torque limits " + ("from the URDF" if torque_limit == "urdf" else str(torque_limit)))
    return reference, plant, friction, torque_limit, scenario.get("duration", 10.0), "; ".join(notes) or "nominal plant"


def run_scenario(robot, controllers=tuple(CONTROLLERS), duration=None, dt=1e-3):
    """Yield (controller name, plant description, Result) for each controller."""
    reference, plant, friction, torque_limit, default_duration, notes = scenario_setup(robot)
    duration = default_duration if duration is None else duration
    for name in controllers:
        controller = CONTROLLERS[name](robot)
        result = simulate(robot, controller, reference, duration, plant=plant, friction=friction, torque_limit=torque_limit, dt=dt)
        yield name, notes, result


def scenario_table(rows) -> str:
    """One line per (controller, joint): RMSE, max error, settling time, RMS torque."""
    lines = [f"{'ctrl':<6} {'joint':<22} {'RMSE [rad]':>11} {'max |e|':>10} {'settling [s]':>13} {'RMS tau':>9} {'TV tau/s':>9}"]
    for name, result in rows:
        m = result.metrics()
        for j, joint in enumerate(result.joint_names):
            settle = m["settling_time"][j]
            lines.append(
                f"{name:<6} {joint:<22} {m['rmse'][j]:>11.4g} {m['max_error'][j]:>10.4g} "
                f"{(f'{settle:.3g}' if np.isfinite(settle) else 'never'):>13} {m['rms_torque'][j]:>9.4g} {m['chattering'][j]:>9.4g}"
            )
    return "\n".join(lines)
