"""adsmc.testing: every bundled controller, reference and plant keeps its contract, on
robots of each kind; a user's that breaks one is refused with a ContractError naming the
property; and the protocol of release 0.1 (Controller._control) still works, with a
DeprecationWarning."""

import pickle

import numpy as np
import pytest

import adsmc
from adsmc.testing import check_controller, check_plant, check_reference

from conftest import TREE_URDF, example

PD = example("pd_gravity").PDGravity
EULER = example("euler_plant").EulerPlant


@pytest.fixture(scope="module", params=["paper_2dof", "tree", "panda"])
def robot(request):
    return adsmc.load_robot(TREE_URDF if request.param == "tree" else request.param)


@pytest.mark.parametrize("controller", ["adsmc", "smc", "ctc", PD])
def test_every_bundled_controller_and_the_examples_keep_the_contract(robot, controller):
    speed = check_controller(controller, robot)
    assert speed.seconds > 0 and speed.rnea > 0 and str(speed).endswith(" × pin.rnea)")  # the report, in rnea calls


def test_adsmc_keeps_it_on_either_backend_and_on_eq28(robot):
    check_controller(adsmc.ADSMC(robot, backend="numpy"))
    check_controller(adsmc.ADSMC(adsmc.PaperTwoDof()))


def test_a_pickled_adsmc_keeps_its_state_as_one_array():
    """Its state attributes are views into one array the compiled step writes: a pickled
    copy must hold views again, or its observer never moves (it did before this check)."""
    robot = adsmc.load_robot("paper_2dof")
    controller = adsmc.ADSMC(robot)
    controller.compute(0.0, np.zeros(2), np.zeros(2), np.full(2, 0.1), np.zeros(2), np.zeros(2))
    copy = pickle.loads(pickle.dumps(controller))
    assert np.shares_memory(copy._beta, copy._state.work) and np.shares_memory(copy._state.block("beta"), copy._state.work)
    np.testing.assert_array_equal(copy.d_hat, controller.d_hat)


def test_every_bundled_reference_keeps_the_contract(robot, tmp_path):
    home = robot.home
    check_reference(adsmc.Sinusoid(home, 0.1, 0.5, robot=robot), robot, 2.0)
    check_reference(adsmc.MultiSine(home, [(0.05, 0.3, 0.0), (0.03, 0.7, 1.0)], robot=robot), robot, 2.0)
    check_reference(adsmc.Quintic(home, robot.integrate(home, np.full(robot.nv, 0.1)), 1.0, robot=robot), robot, 1.5)
    t = np.linspace(0.0, 1.0, 11)
    samples = np.array([robot.integrate(home, 0.1 * np.sin(x) * np.ones(robot.nv)) for x in t])
    check_reference(adsmc.Trajectory(t, samples, robot=robot), robot, 1.0, tolerance=1e-3)
    waypoints = [robot.difference(robot.neutral(), home), robot.difference(robot.neutral(), home) + 0.1]
    check_reference(adsmc.Waypoints(robot, waypoints, 1.0, 4.0, 40.0), robot, 1.0, tolerance=1e-3)


def test_the_plants_keep_the_contract(robot):
    check_plant(adsmc.RigidBodyPlant(robot), robot)
    check_plant(adsmc.MuJoCoPlant(robot))
    check_plant(EULER(robot, 3))


class Shared(adsmc.ComputedTorque):
    """A controller whose integral lives on the class: two instances share it."""

    integral = np.zeros(2)

    def law(self, t, q, v, q_d, v_d, a_d):
        type(self).integral += self.dynamics.difference_unchecked(q, q_d)
        return super().law(t, q, v, q_d, v_d, a_d) + type(self).integral

    def reset(self):
        type(self).integral[:] = 0.0


class Remembers(adsmc.ComputedTorque):
    """A controller whose reset forgets nothing."""

    def __init__(self, dynamics, **gains):
        super().__init__(dynamics, **gains)
        self.calls = 0

    def law(self, t, q, v, q_d, v_d, a_d):
        self.calls += 1
        return super().law(t, q, v, q_d, v_d, a_d) * (1.0 + 1e-3 * self.calls)


class Wide(adsmc.ComputedTorque):
    def law(self, t, q, v, q_d, v_d, a_d):
        return np.zeros(self.dynamics.nv + 1)


class Mutates(adsmc.ComputedTorque):
    """A law that changes the state it is given (in a run, the plant's own)."""

    def law(self, t, q, v, q_d, v_d, a_d):
        q += 0.01
        return super().law(t, q, v, q_d, v_d, a_d)


class LateFailure(adsmc.ComputedTorque):
    def law(self, t, q, v, q_d, v_d, a_d):
        if t > 0.05:
            raise KeyError("gain schedule")
        return super().law(t, q, v, q_d, v_d, a_d)


class Unpicklable(adsmc.ComputedTorque):
    def __init__(self, dynamics, **gains):
        super().__init__(dynamics, **gains)
        self.schedule = lambda t: 1.0


class Growing(adsmc.ComputedTorque):
    signal_names = ("history",)

    def law(self, t, q, v, q_d, v_d, a_d):
        self.history = np.zeros(1 + int(round(t / 1e-3)) % 3)
        return super().law(t, q, v, q_d, v_d, a_d)


class Unkept(adsmc.ComputedTorque):
    gain_names = ("kp", "kd", "ki", "torque_limit")


class Drifting(adsmc.Sinusoid):
    """A reference whose a_d is not the derivative of its v_d."""

    def offset(self, times):
        dq, v, a = super().offset(times)
        return dq, v, a + 1.0


class Loud(adsmc.ComputedTorque):
    signal_names = ("loudness",)

    def law(self, t, q, v, q_d, v_d, a_d):
        self.loudness = np.array([[1.0]])
        return super().law(t, q, v, q_d, v_d, a_d)


@pytest.mark.parametrize("controller, message", [
    (Shared, "two Shared instances must share no state: driving one changed the other's torques"),
    (Remembers, "Remembers after reset() must compute the torques of its first run: reset() must forget every state"),
    (Wide, "Wide.compute over 100 control periods failed: SimulationError: Wide.law must return nv = 2 real torques "
           "[N·m], at t = 0 s it returned shape (3,) of float64"),
    (Mutates, "Mutates.compute over 100 control periods failed: SimulationError: Mutates.law raised ValueError at t = 0 s: "
              "'output array is read-only' (a law must not change its arguments: they are the run's own)"),
    (LateFailure, "LateFailure.compute over 100 control periods failed: SimulationError: LateFailure.law raised KeyError "
                  "at t = 0.051 s"),
    (Unpicklable, "pickling Unpicklable (a sweep's workers receive it pickled) failed: "),
    (Growing, "Growing's signals (signal_names) must keep their shapes, got [(1,)] then [(2,)] at t = 0.001 s"),
    (Unkept, "Unkept declares the gain 'ki' (gain_names) but keeps no attribute of that name"),
    (Loud, "Loud.loudness (signal_names) must be a finite number or a 1-D array of them after compute"),
])
def test_a_controller_that_breaks_the_contract_is_named_with_the_property(controller, message):
    with pytest.raises(adsmc.ContractError) as caught:
        check_controller(controller, adsmc.load_robot("paper_2dof"))
    assert str(caught.value).startswith(message), str(caught.value)
    assert isinstance(caught.value, AssertionError)


class Reusing(adsmc.Sinusoid):
    """A correct reference that hands out the same arrays each call (as a buffer would)."""

    def sample(self, times):
        fresh = super().sample(times)
        if getattr(self, "_buffers", None) is None or self._buffers[0].shape != fresh[0].shape:
            self._buffers = tuple(np.empty_like(x) for x in fresh)
        for buffer, x in zip(self._buffers, fresh):
            buffer[:] = x
        return self._buffers


def swing(t):
    return np.array([np.sin(t), 0.0]), np.array([np.cos(t), 0.0]), np.array([-np.sin(t), 0.0])


class OffCircle(adsmc.Reference):
    def __init__(self, robot):
        super().__init__(robot=robot)

    def sample(self, times):
        n = len(times)
        return np.full((n, self.nq), 0.5), np.zeros((n, self.nv)), np.zeros((n, self.nv))


def test_a_reference_whose_derivatives_are_not_its_own_is_refused():
    robot = adsmc.load_robot("paper_2dof")
    with pytest.raises(adsmc.ContractError, match="Drifting's a_d must be the derivative of v_d: at t = "):
        check_reference(Drifting(robot.home, 0.1, 0.5, robot=robot), robot, 1.0)


def test_the_reference_check_takes_a_buffered_reference_and_a_callable_and_refuses_a_point_off_the_circle(tree_robot):
    robot = adsmc.load_robot("paper_2dof")
    check_reference(Reusing(robot.home, 0.1, 0.5, robot=robot), robot, 1.0)
    check_reference(swing, robot, 1.0)  # a function of a module: it pickles (a lambda does not, and is refused so)
    with pytest.raises(adsmc.ContractError, match="pickling FunctionReference .* failed: "):
        check_reference(lambda t: swing(t), robot, 1.0)
    with pytest.raises(adsmc.ContractError, match="OffCircle's q_d of continuous joint '.*' must be a \\(cos, sin\\) on "
                                                  "the unit circle, at t = 1e-05 s it is not"):
        check_reference(OffCircle(tree_robot), tree_robot, 1.0)
    with pytest.raises(adsmc.InputError, match="duration must be a number > 0"):
        check_reference(adsmc.Sinusoid(robot.home, 0.1, 0.5, robot=robot), robot, -1.0)


def test_a_bundled_cartesian_reference_on_a_short_fast_line_keeps_the_contract(ur5):
    import pinocchio as pin

    pin.framesForwardKinematics(ur5.model, ur5.data, ur5.home)
    start = ur5.data.oMf[ur5.model.getFrameId("tool0")].translation
    times = np.linspace(0.0, 0.3, 31)
    s = times / 0.3
    line = start + np.outer(s**3 * (10 - 15 * s + 6 * s**2), [0.02, 0.0, 0.0])
    check_reference(adsmc.CartesianReference(ur5, "tool0", times, line), ur5)


class InPlace(adsmc.RigidBodyPlant):
    """A plant that moves its state arrays in place."""

    def step(self, t, tau, dt):
        q, v = self.q, self.v
        first = super().step(t, tau, dt)
        q[:], v[:] = self.q, self.v
        self.q, self.v = q, v
        return first


class Late(adsmc.RigidBodyPlant):
    """A plant whose step returns the acceleration at the end of the period."""

    def step(self, t, tau, dt):
        super().step(t, tau, dt)
        return self.acceleration(t + dt, tau)


class Still(adsmc.RigidBodyPlant):
    """A plant that never moves."""

    def step(self, t, tau, dt):
        first = self.acceleration(t, tau)
        self.q, self.v = self.q.copy(), self.v.copy()
        return first


class Backwards(adsmc.RigidBodyPlant):
    """A plant stepped the wrong way round."""

    def step(self, t, tau, dt):
        return super().step(t, tau, -dt)


class Undisturbed(adsmc.RigidBodyPlant):
    """A plant that leaves d2 out of its acceleration."""

    def acceleration_at(self, t, q, v, tau):
        return self.dynamics.forward_dynamics(q, v, tau + (0 if self.friction is None else self.friction.torque(v)))


class Frictionless(adsmc.RigidBodyPlant):
    def start(self, q0, v0, disturbance, friction):
        super().start(q0, v0, disturbance, None)


class Opaque(adsmc.RigidBodyPlant):
    def describe(self):
        return {"engine": "opaque", "model": object()}


def test_a_plant_of_another_robot_is_refused():
    with pytest.raises(adsmc.ContractError, match="RigidBodyPlant moves a robot of nq = 2, nv = 2; the model has nq = 6"):
        check_plant(adsmc.RigidBodyPlant(adsmc.load_robot("paper_2dof")), adsmc.load_robot("ur5"))


@pytest.mark.parametrize("plant, message", [
    (InPlace, "InPlace.step must leave new q and v arrays and the previous ones unchanged"),
    (Late, "Late.step must return the acceleration at the state it started from"),
    (Opaque, "Opaque.describe() must be plain JSON data (it is recorded with every run)"),
    (Still, "Still.step must move q by v dt over a short step"),
    (Backwards, "Backwards.step must move q by v dt over a short step"),
    (Undisturbed, "Undisturbed.acceleration_at must add the matched disturbance d2 (plant (2))"),
    (Frictionless, "Frictionless.acceleration_at must add the friction's torque"),
])
def test_a_plant_that_breaks_the_contract_is_named_with_the_property(plant, message):
    with pytest.raises(adsmc.ContractError) as caught:
        check_plant(plant(adsmc.load_robot("paper_2dof")))
    assert str(caught.value).startswith(message), str(caught.value)


def test_the_old_protocol_still_runs_and_says_its_new_name():
    with pytest.warns(DeprecationWarning, match="OldStyle._control is the old name of Controller.law: rename it law"):
        class OldStyle(adsmc.ComputedTorque):
            def _control(self, t, q, v, q_d, v_d, a_d):
                return 2.0 * adsmc.ComputedTorque.law(self, t, q, v, q_d, v_d, a_d)

    robot = adsmc.load_robot("paper_2dof")
    state = (0.0, np.zeros(2), np.zeros(2), np.full(2, 0.1), np.zeros(2), np.zeros(2))
    np.testing.assert_allclose(OldStyle(robot).compute(*state), 2.0 * adsmc.ComputedTorque(robot).compute(*state))
