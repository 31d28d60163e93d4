"""Mimic joints (adsmc.robots.mimic): robots whose joints follow others load with
Pinocchio's mimic model, their dynamics are the full model's in reduced coordinates,
every controller runs them on both plants, and locking takes a leader or a follower."""

import xml.etree.ElementTree as ElementTree

import meshcat
import numpy as np
import pinocchio as pin
import pytest
from example_robot_data import getModelPath

import adsmc
from adsmc.viz.scene import Recorder, RobotScene, frames_of

from conftest import run_cli


def erd_urdf(subpath: str) -> str:
    return f"{getModelPath(subpath)}/{subpath}"


PANDA = erd_urdf("panda_description/urdf/panda.urdf")
BAXTER = erd_urdf("baxter_description/urdf/baxter.urdf")
TIAGO_PRO = erd_urdf("tiago_pro_description/robots/tiago_pro.urdf")
TALOS_FULL = erd_urdf("talos_data/robots/talos_full_v2.urdf")  # its grippers' leaders come after their followers
READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785, 0.02])  # the Panda's ready pose, fingers half open

BODY = ('<link name="{n}"><inertial><origin xyz="0.1 0 0"/><mass value="1"/>'
        '<inertia ixx="0.01" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial></link>')
JOINT = ('<joint name="{n}" type="{t}"><parent link="{p}"/><child link="{c}"/><origin xyz="0.2 0 0"/><axis xyz="0 {y} 1"/>'
         '<limit lower="-1" upper="1" effort="10" velocity="2"/><dynamics damping="{d}" friction="{f}"/>{m}</joint>')


def chain(tmp_path, joints, name="chain.urdf"):
    """A serial chain: ``joints`` are (name, type, mimic element) in order from the base."""
    links = ["base"] + [f"l{i}" for i in range(len(joints))]
    text = "".join(BODY.format(n=link) for link in links[1:])
    for i, (joint, kind, mimic) in enumerate(joints):
        text += JOINT.format(n=joint, t=kind, p=links[i], c=links[i + 1], y=i % 2, d=0.1 * (i + 1), f=0.05 * (i + 1), m=mimic)
    path = tmp_path / name
    path.write_text(f'<robot name="chain"><link name="base"/>{text}</robot>')
    return path


def reduction(path, robot):
    """The file's mimic relations, read here from the URDF alone, as the map from
    ``robot``'s joint positions (angles, for a continuous joint too) to the plain model's
    (every joint independent): x_full = G x + c, v_full = G v. Solved as a linear system:
    one equation per joint ``robot`` keeps, one per <mimic> element."""
    plain = pin.buildModelFromUrdf(str(path))
    index = {plain.names[j]: plain.joints[j].idx_v for j in range(1, plain.njoints)}
    rows, rhs_G, rhs_c = [], [], []
    for k, name in enumerate(robot.joint_names):
        rows.append(np.eye(plain.nv)[index[name]])
        rhs_G.append(np.eye(robot.nv)[k])
        rhs_c.append(0.0)
    for joint in ElementTree.parse(path).getroot().findall("joint"):
        mimic = joint.find("mimic")
        if mimic is None or joint.get("type") == "fixed":
            continue
        row = np.zeros(plain.nv)
        row[index[joint.get("name")]] = 1.0
        row[index[mimic.get("joint")]] -= float(mimic.get("multiplier", "1"))
        rows.append(row)
        rhs_G.append(np.zeros(robot.nv))
        rhs_c.append(float(mimic.get("offset", "0")))
    A = np.array(rows)
    G = np.linalg.lstsq(A, np.array(rhs_G), rcond=None)[0]
    c = np.linalg.lstsq(A, np.array(rhs_c), rcond=None)[0]
    assert np.allclose(A @ G, rhs_G) and np.allclose(A @ c, rhs_c)  # the relations hold exactly
    return plain, G, c


def full_configuration(robot, plain, G, c, q):
    """The plain model's configuration where ``robot`` is at ``q``."""
    return pin.integrate(plain, pin.neutral(plain), G @ robot.difference(robot.neutral(), q) + c)


@pytest.mark.parametrize("path", [PANDA, BAXTER, TIAGO_PRO, TALOS_FULL], ids=["panda", "baxter", "tiago_pro", "talos_full"])
def test_a_mimic_robots_dynamics_are_the_full_models_in_reduced_coordinates(path, rng):
    robot = adsmc.load_robot(path)
    assert robot.mimics
    plain, G, c = reduction(path, robot)
    data = plain.createData()
    assert robot.nv == plain.nv - len(robot.mimics)
    for _ in range(3):
        q, v, a = robot.random_configuration(rng), rng.normal(size=robot.nv), rng.normal(size=robot.nv)
        q_full, v_full, a_full = full_configuration(robot, plain, G, c, q), G @ v, G @ a
        M_full = pin.crba(plain, data, q_full)
        M_full = np.triu(M_full) + np.triu(M_full, 1).T
        scale = np.abs(M_full).max()
        np.testing.assert_allclose(robot.mass_matrix(q), G.T @ M_full @ G, atol=1e-12 * scale)
        np.testing.assert_allclose(robot.inverse_dynamics(q, v, a), G.T @ pin.rnea(plain, data, q_full, v_full, a_full),
                                   atol=1e-10 * max(scale, 1.0))
        np.testing.assert_allclose(robot.gravity(q), G.T @ pin.computeGeneralizedGravity(plain, data, q_full),
                                   atol=1e-10 * max(scale, 1.0))
        tau = rng.normal(size=robot.nv)
        reduced = np.linalg.solve(G.T @ M_full @ G, tau - G.T @ pin.nonLinearEffects(plain, data, q_full, v_full))
        np.testing.assert_allclose(robot.forward_dynamics(q, v, tau), reduced, rtol=1e-7, atol=1e-7)


def test_the_panda_loads_by_path_with_its_second_finger_following_the_first():
    robot = adsmc.load_robot(PANDA)
    assert (robot.nq, robot.nv) == (8, 8)
    assert robot.joint_names[-1] == "panda_finger_joint1" and "panda_finger_joint2" not in robot.joint_names
    assert robot.mimics == {"panda_finger_joint2": ("panda_finger_joint1", 1.0, 0.0)}
    # what the file says of the follower acts through its leader: damping 0.3 + 1² x 0.3 N·s/m
    assert robot.damping[-1] == pytest.approx(0.6)
    assert (robot.lower_position_limit[-1], robot.upper_position_limit[-1]) == (0.0, 0.04)


def test_a_follower_of_a_follower_and_a_follower_before_its_leader_are_resolved(tmp_path, rng):
    path = chain(tmp_path, [("a", "revolute", '<mimic joint="c" multiplier="-2" offset="0.1"/>'),  # before its leader
                            ("b", "revolute", ""),
                            ("c", "revolute", ""),
                            ("d", "revolute", '<mimic joint="a" multiplier="0.5" offset="0.2"/>')])  # of a follower
    robot = adsmc.load_robot(path)
    assert robot.joint_names == ("a", "b")  # the group of c leads with its first joint, a
    leader, s, o = robot.mimics["c"]
    assert leader == "a" and s == pytest.approx(-0.5) and o == pytest.approx(0.05)  # c = (a - 0.1) / -2
    leader, s, o = robot.mimics["d"]
    assert leader == "a" and s == pytest.approx(0.5) and o == pytest.approx(0.2)
    plain, G, c = reduction(path, robot)
    q = robot.random_configuration(rng)
    M = pin.crba(plain, plain.createData(), full_configuration(robot, plain, G, c, q))
    np.testing.assert_allclose(robot.mass_matrix(q), G.T @ (np.triu(M) + np.triu(M, 1).T) @ G, atol=1e-12)
    # a's limits are its own and those its followers' put on it: c = -a/2 + 0.05 in [-1, 1], d = a/2 + 0.2 in [-1, 1]
    assert (robot.lower_position_limit[0], robot.upper_position_limit[0]) == (pytest.approx(-1.0), pytest.approx(1.0))
    assert robot.damping[0] == pytest.approx(0.1 + 0.25 * 0.3 + 0.25 * 0.4)


def test_joints_below_a_follower_have_the_full_models_dynamics_call_after_call(tmp_path, rng):
    # b and d sit below the followers a and c: Pinocchio's CRBA in its default convention
    # adds to M on a reused Data there, and its Coriolis matrix is wrong with mimic joints
    path = chain(tmp_path, [("a", "revolute", ""), ("b", "revolute", '<mimic joint="a" multiplier="-0.5" offset="0.1"/>'),
                            ("c", "revolute", ""), ("d", "revolute", '<mimic joint="c" multiplier="2" offset="0"/>'),
                            ("e", "revolute", "")])
    robot = adsmc.load_robot(path)
    plain, G, c = reduction(path, robot)
    for _ in range(4):
        q, v, h = robot.random_configuration(rng), rng.normal(size=robot.nv), 1e-6
        M_full = pin.crba(plain, plain.createData(), full_configuration(robot, plain, G, c, q))
        np.testing.assert_allclose(robot.mass_matrix(q), G.T @ (np.triu(M_full) + np.triu(M_full, 1).T) @ G, atol=1e-12)
        C = robot.coriolis_matrix(q, v)
        np.testing.assert_allclose(C @ v, robot.nonlinear_effects(q, v) - robot.gravity(q), atol=1e-10)
        rate = (robot.mass_matrix(robot.integrate(q, h * v)) - robot.mass_matrix(robot.integrate(q, -h * v))) / (2 * h)
        np.testing.assert_allclose(rate - 2 * C, -(rate - 2 * C).T, atol=1e-6 * np.abs(rate).max())


def test_a_follower_of_a_continuous_joint_takes_its_leaders_angle_on_mujoco(tmp_path):
    path = chain(tmp_path, [("a", "continuous", ""), ("b", "continuous", '<mimic joint="a" multiplier="1" offset="0.2"/>')])
    robot = adsmc.load_robot(path)
    assert (robot.nq, robot.nv) == (2, 1)
    robot.home = np.array([np.cos(0.7), np.sin(0.7)])
    reference = adsmc.Sinusoid(robot.home, [0.5], 0.5, robot=robot)
    on_pinocchio = adsmc.simulate(robot, adsmc.ADSMC(robot), reference, 0.5)
    on_mujoco = adsmc.simulate(robot, adsmc.ADSMC(robot), reference, 0.5, plant=adsmc.MuJoCoPlant(robot))
    assert np.abs(on_mujoco.q - on_pinocchio.q).max() < 1e-7


@pytest.mark.parametrize("joints, message", [
    ([("a", "revolute", '<mimic joint="z"/>')], "joint 'a' mimics joint 'z', which the URDF does not have"),
    ([("a", "revolute", '<mimic joint="a"/>')], "joint 'a' mimics itself"),
    ([("a", "revolute", '<mimic joint="b"/>'), ("b", "revolute", '<mimic joint="a"/>')],
     "joints 'a', 'b' mimic one another in a loop"),
    ([("a", "fixed", ""), ("b", "revolute", '<mimic joint="a"/>')],
     "joint 'b' mimics the fixed joint 'a'; a mimic follows a movable joint"),
    ([("a", "continuous", ""), ("b", "revolute", '<mimic joint="a"/>')],
     "joint 'b' (revolute) mimics joint 'a' (continuous); Pinocchio models a mimic between joints of one kind"),
    ([("a", "revolute", '<mimic joint="b" multiplier="abc"/>'), ("b", "revolute", "")],
     "joint 'a': <mimic multiplier='abc'> must be 1 finite number"),
    ([("a", "revolute", ""), ("b", "revolute", '<mimic joint="a"/><mimic joint="a" multiplier="2"/>')],
     "joint 'b' has 2 <mimic> elements; a joint follows one leader (keep one)"),
])
def test_a_mimic_adsmc_cannot_model_is_refused_by_name(tmp_path, joints, message):
    path = chain(tmp_path, joints + [("tip", "revolute", "")])
    with pytest.raises(adsmc.ModelError) as caught:
        adsmc.load_robot(path)
    assert str(caught.value).startswith(f"{path.resolve()}: {message}"), str(caught.value)


@pytest.fixture(scope="module")
def panda():
    robot = adsmc.load_robot(PANDA)
    robot.home = READY.copy()
    return robot


@pytest.mark.parametrize("name", ["adsmc", "smc", "ctc"])
def test_every_controller_tracks_the_free_fingered_panda_on_both_plants(panda, name):
    """The mimic finger moves: its reference is a sinusoid too, and the file's damping
    (0.3 N·s/m on each finger, on the leader as 0.6) acts on both plants. MuJoCo ties the
    follower by its stiffened equality constraint: the two plants agree to 1e-8 (rad, m)
    over 1 s (measured: 4e-10 without the damping; with MuJoCo's default softness 6e-6)."""
    reference = adsmc.Sinusoid(panda.home, [0.2] * 7 + [0.01], 0.25, robot=panda)
    controller = {"adsmc": adsmc.ADSMC, "smc": adsmc.ClassicSMC, "ctc": adsmc.ComputedTorque}[name]
    on_pinocchio = adsmc.simulate(panda, controller(panda), reference, 1.0)
    on_mujoco = adsmc.simulate(panda, controller(panda), reference, 1.0, plant=adsmc.MuJoCoPlant(panda))
    assert on_pinocchio.metrics()["rmse"].max() < 5e-3  # CTC's, the weakest: 1.6e-3 on the finger
    assert np.abs(on_mujoco.q - on_pinocchio.q).max() < 1e-8


def test_the_follower_moves_with_its_leader_in_the_playback(panda):
    q = np.array([READY, READY])
    q[1, -1] = 0.04  # the leader finger opens
    recorder = Recorder()
    scene = RobotScene(meshcat.Visualizer(window=recorder), panda, ghost=False)
    scene.viewer.set_animation(scene.animation(frames_of(panda, _Run(q), fps=1.0)))
    tracks = {clip["path"]: clip["clip"]["tracks"] for command in recorder.commands if command["type"] == "set_animation"
              for clip in command["animations"]}
    moved = {path.rsplit("/", 1)[-1]: not np.allclose(*[key["value"] for key in track["keys"]])
             for path, tracks_of in tracks.items() for track in tracks_of if track["name"] == ".position"}
    assert moved["panda_rightfinger_0"] and moved["panda_leftfinger_0"]  # the follower, and its leader
    assert not moved["panda_hand_0"]


class _Run:
    """The fields of a Result that playback reads, for two hand-made samples."""

    def __init__(self, q):
        self.t, self.q, self.q_d, self.controller = np.arange(len(q), dtype=float), q, q, "none"


@pytest.mark.parametrize("locked, positions", [
    (["panda_finger_joint1"], {"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02}),
    (["panda_finger_joint2"], {"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02}),
    ({"panda_finger_joint2": 0.03}, {"panda_finger_joint1": 0.03, "panda_finger_joint2": 0.03}),
    ({"panda_finger_joint1": 0.01, "panda_finger_joint2": 0.01}, {"panda_finger_joint1": 0.01, "panda_finger_joint2": 0.01}),
])
def test_locking_a_leader_or_a_follower_locks_the_pair(locked, positions):
    robot = adsmc.load_robot(PANDA, locked_joints=locked)
    assert robot.nv == 7 and not robot.mimics
    assert robot.locked_joints == pytest.approx(positions)


def test_locking_another_joint_keeps_the_mimic_and_the_pair_moves_on_both_plants():
    robot = adsmc.load_robot(PANDA, locked_joints=["panda_joint1"])
    assert robot.nv == 7 and robot.mimics == {"panda_finger_joint2": ("panda_finger_joint1", 1.0, 0.0)}
    robot.home = READY[1:].copy()
    reference = adsmc.Sinusoid(robot.home, [0.2] * 6 + [0.01], 0.25, robot=robot)
    on_pinocchio = adsmc.simulate(robot, adsmc.ADSMC(robot), reference, 0.5)
    on_mujoco = adsmc.simulate(robot, adsmc.ADSMC(robot), reference, 0.5, plant=adsmc.MuJoCoPlant(robot))
    assert np.abs(on_mujoco.q - on_pinocchio.q).max() < 1e-8


@pytest.mark.parametrize("locked, message", [
    ({"panda_finger_joint1": 0.01, "panda_finger_joint2": 0.03},
     "locked_joints locks 'panda_finger_joint1' and 'panda_finger_joint2', which move together (mimic joints), at positions "
     "no position of 'panda_finger_joint1' gives both: 'panda_finger_joint1' at 0.01 puts it at 0.01, 'panda_finger_joint2' "
     "at 0.03 at 0.03"),
    ({"panda_finger_joint2": 0.05},
     "locked_joints['panda_finger_joint2'] must put its leader 'panda_finger_joint1' within the limits [0, 0.04] (the mimic "
     "relation gives 0.05), got 0.05"),
    (["panda_finger_joint3"], "locked_joints must name joints of panda"),
])
def test_a_lock_no_position_of_the_pair_can_hold_is_refused(locked, message):
    with pytest.raises(adsmc.InputError) as caught:
        adsmc.load_robot(PANDA, locked_joints=locked)
    assert str(caught.value).startswith(message), str(caught.value)


def test_the_users_lock_of_a_pair_overrides_the_robot_files(tmp_path):
    path = tmp_path / "p.toml"
    path.write_text(f'name = "p"\ndescription = "a Panda"\n[model]\nurdf = "{PANDA}"\nlocked_joints = {{ panda_finger_joint1 = 0.01 }}\n')
    robot = adsmc.load_robot(path, locked_joints={"panda_finger_joint2": 0.03})
    assert robot.locked_joints == pytest.approx({"panda_finger_joint1": 0.03, "panda_finger_joint2": 0.03})


def test_locking_a_follower_held_still_keeps_the_files_lock_of_its_leader(tmp_path):
    # b follows a with multiplier 0: it moves with nothing, so locking it leaves a's lock alone
    urdf = chain(tmp_path, [("a", "revolute", ""), ("b", "revolute", '<mimic joint="a" multiplier="0" offset="0.3"/>'),
                            ("c", "revolute", "")])
    path = tmp_path / "r.toml"
    path.write_text(f'name = "r"\ndescription = "d"\n[model]\nurdf = "{urdf}"\nlocked_joints = {{ a = 0.2 }}\n')
    robot = adsmc.load_robot(path, locked_joints=["b"])
    assert robot.joint_names == ("c",) and robot.locked_joints == pytest.approx({"a": 0.2, "b": 0.3})


def test_a_run_locks_a_joint_of_a_robot_file_that_locks_its_own():
    # panda.toml locks the fingers and gives its per-joint lists for the 7 arm joints left:
    # the run's lock cuts those lists again, to the joints it leaves
    robot = adsmc.load_robot("panda", locked_joints=["panda_joint7"])
    whole = adsmc.load_robot("panda")
    assert robot.joint_names == whole.joint_names[:6]
    assert robot.scenario["amplitude"] == whole.scenario["amplitude"][:6]
    assert robot.scenario["viscous"] == whole.scenario["viscous"][:6]
    locked_second = adsmc.load_robot("panda", locked_joints=["panda_joint2"])
    assert locked_second.scenario["frequency"] == [0.2, 0.3, 0.35, 0.4, 0.45, 0.5]


def test_robots_describes_the_mimic_joints(tmp_path):
    done = run_cli("robots", PANDA, "--json", tmp_path / "r.json")
    assert done.returncode == 0, done.stderr
    assert "mimic: panda_finger_joint2 = 1 × panda_finger_joint1 + 0" in done.stdout
    import json

    described = json.loads((tmp_path / "r.json").read_text())["robots"][0]
    assert described["mimics"] == {"panda_finger_joint2": {"leader": "panda_finger_joint1", "multiplier": 1.0, "offset": 0.0}}
    assert [joint["name"] for joint in described["joints"]][-1] == "panda_finger_joint1"
