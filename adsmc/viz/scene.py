"""The Meshcat scene of a recorded run, as meshcat commands: the robot's visual geometry,
a white background and a camera that frames the motion, optionally the reference as a
translucent ghost robot and the end-effector path as a line, and the motion itself.

One scene serves both outputs: :mod:`adsmc.viz.live` sends the commands to a meshcat
server, :mod:`adsmc.viz.html` writes them into an offline page. Geometry comes from the
robot's URDF through Pinocchio (``buildGeomFromUrdf``, visual geometry only); meshes are
sent as triangle arrays (vertices float32, faces uint32), far smaller than their COLLADA
files.
"""

from __future__ import annotations

import os
import re
import uuid
import warnings

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
from pinocchio.visualize import MeshcatVisualizer
from pinocchio.visualize.meshcat_visualizer import loadMesh

from ..checks import Bound, flag, instance, number, text
from ..dynamics.robot import RobotDynamics
from ..errors import InputError
from ..native import native_message, native_stderr

__all__ = ["Frames", "RobotScene", "Recorder", "check_flags", "frames_of", "mesh_files", "visual_model"]


def visual_model(robot: RobotDynamics) -> pin.GeometryModel:
    """The visual geometry of ``robot``'s URDF or MJCF, its meshes resolved through its
    ``package_dirs``.

    Raises
    ------
    InputError
        A mesh cannot be found or read (the loader's message, on one line).
    """
    packages = [str(p) for p in robot.package_dirs]
    try:
        with native_stderr() as loader:
            if robot.mjcf_path is not None:
                model = pin.buildGeomFromMJCF(robot.model, str(robot.mjcf_path), pin.GeometryType.VISUAL)
            else:
                model = pin.buildGeomFromUrdf(robot.model, str(robot.urdf_path), pin.GeometryType.VISUAL,
                                              package_dirs=packages)
    except (ValueError, RuntimeError) as error:  # a mesh that cannot be found or read
        said = f" (the mesh loader: {loader.condensed()})" if loader.lines else ""
        raise InputError(f"cannot read the visual geometry of {robot.name!r} ({robot.urdf_path or robot.mjcf_path}): "
                         f"{native_message(str(error))}{said}") from None
    loader.show()
    return model


def mesh_files(robot: RobotDynamics) -> list:
    """The mesh files ``robot``'s visual geometry reads, as (label, path) pairs: inputs no
    output of a command that draws the robot may overwrite."""
    paths = {g.meshPath for g in visual_model(robot).geometryObjects if g.meshPath}
    return [(f"a mesh of {robot.name}", path) for path in sorted(paths) if os.path.isfile(path)]

#: the display rates a scene accepts [frames/s]
FPS = Bound(0.0, 240.0, low_open=True)

#: colour of a mesh whose URDF gives none (RGBA): brushed aluminium, visible on white
MESH_COLOR = (0.62, 0.64, 0.68, 1.0)
#: colour of the ghost robot drawn at the reference configuration (RGBA)
GHOST_COLOR = (0.2, 0.5, 1.0, 0.3)
PATH_COLOR = 0xD62728  # the end effector's path
REFERENCE_PATH_COLOR = 0x3366CC  # the same point on the reference
ROBOT, GHOST = "robot", "reference"


#: meshcat names each geometry, material and object by a random (time-based) UUID
_UUID = re.compile(r"[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}")


class Recorder:
    """A meshcat window that keeps each command (lowered to a dict) instead of sending it.

    meshcat's random UUIDs are renumbered in order of first appearance, so that the same
    scene always records the same commands (and an exported page the same bytes).
    """

    def __init__(self):
        self.commands: list[dict] = []
        self._ids: dict[str, str] = {}

    def send(self, command) -> None:
        self.commands.append(self._renumbered(command.lower()))

    def _renumbered(self, value):
        if isinstance(value, dict):
            return {key: self._renumbered(item) for key, item in value.items()}
        if isinstance(value, (list, tuple)):
            return [self._renumbered(item) for item in value]
        if isinstance(value, str) and _UUID.fullmatch(value):
            return self._ids.setdefault(value, str(uuid.UUID(int=len(self._ids) + 1)))
        return value


class _Geometry(MeshcatVisualizer):
    """Pinocchio's meshcat visualizer, sending meshes as triangle arrays and giving
    uncoloured meshes :data:`MESH_COLOR`."""

    def loadMeshFromFile(self, geometry_object):
        return loadMesh(geometry_object.geometry)

    def loadViewerGeometryObject(self, geometry_object, geometry_type, color=None):
        if color is None and not geometry_object.overrideMaterial:
            color = np.array(MESH_COLOR)
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # Pinocchio only warns about a geometry it cannot show
            try:
                super().loadViewerGeometryObject(geometry_object, geometry_type, color)
            except Warning as warning:
                raise InputError(f"cannot show the geometry {geometry_object.name!r}: {warning}") from None


def check_flags(**flags) -> None:
    """Refuse a display option that is not True or False."""
    for name, value in flags.items():
        flag(name, value)


class Frames:
    """The samples of a run shown on screen: times [s] from 0 at ``fps`` frames per second
    (decimated from the recorded rate), and q, q_d at those times."""

    def __init__(self, t: np.ndarray, q: np.ndarray, q_d: np.ndarray, fps: float):
        self.t, self.q, self.q_d, self.fps = t, q, q_d, fps


def frames_of(robot: RobotDynamics, result, fps: float = 30.0) -> Frames:
    """The run ``result`` of ``robot``, one sample per display frame (the nearest recorded one)."""
    instance("robot", robot, RobotDynamics, "an adsmc RobotDynamics (adsmc.load_robot)")
    if robot.urdf_path is None and robot.mjcf_path is None:
        raise InputError(f"robot {robot.name!r} has no URDF or MJCF, so no geometry to show")
    for name in ("t", "q", "q_d"):
        if not isinstance(getattr(result, name, None), np.ndarray):
            raise InputError(f"result must be an adsmc Result (adsmc.simulate), got {type(result).__name__}")
    if result.q.shape[1] != robot.nq:
        raise InputError(f"the result has {result.q.shape[1]} coordinates per sample, robot {robot.name!r} has nq = {robot.nq}")
    fps = number("fps", fps, FPS, "frames/s")
    t = result.t - result.t[0]
    shown = np.arange(0.0, t[-1] + 0.5 / fps, 1.0 / fps)
    index = np.rint(np.interp(shown, t, np.arange(t.size))).astype(int)  # the nearest recorded sample
    return Frames(shown, result.q[index], result.q_d[index], fps)


class RobotScene:
    """The scene of ``robot`` drawn into ``viewer`` (a ``meshcat.Visualizer``): the robot
    under ``robot/``, the ghost under ``reference/``, paths under ``paths/``.

    frame : the frame whose path is drawn (default: the model's last frame, e.g. UR5's tool0).
    """

    def __init__(self, viewer: meshcat.Visualizer, robot: RobotDynamics, ghost: bool = True, frame: str | None = None):
        self.viewer, self.robot = viewer, robot
        frame = robot.last_frame if frame is None else text("frame", frame)
        if not robot.model.existFrame(frame):
            raise InputError(f"robot {robot.name!r} has no frame {frame!r}")
        self.frame_id = robot.model.getFrameId(frame)
        self.visual_model = visual_model(robot)
        self.bodies = {ROBOT: self._load(ROBOT, None)}
        if ghost:
            self.bodies[GHOST] = self._load(GHOST, np.array(GHOST_COLOR))

    def _load(self, root: str, color) -> _Geometry:
        body = _Geometry(self.robot.model, None, self.visual_model)
        body.initViewer(viewer=self.viewer)
        body.loadViewerModel(rootNodeName=root, visual_color=color)
        return body

    @property
    def vertices(self) -> int:
        """Vertices of one copy of the robot's visual meshes (primitives count none)."""
        return sum(g.geometry.num_vertices for g in self.visual_model.geometryObjects if hasattr(g.geometry, "num_vertices"))

    def stage(self, frames: Frames, path: bool = True) -> None:
        """White background, a camera framing every pose of ``frames``, the first pose,
        and the end-effector paths (run and reference) when ``path``."""
        viewer = self.viewer
        for side in ("top_color", "bottom_color"):
            viewer["/Background"].set_property(side, [1.0, 1.0, 1.0])
        (run, joints), (reference, _) = self.positions(frames.q), self.positions(frames.q_d)
        # meshcat's orbit controls look at the world origin, the robot's base: the camera
        # sits from the front-right and above, 1.5 reaches away (the farthest any joint
        # gets, 75 degree field of view); its node is y-up, (x, z, -y) of the z-up world
        reach = max(float(max(np.linalg.norm(run, axis=-1).max(), np.linalg.norm(joints, axis=-1).max())), 0.1)
        eye = np.array([1.0, -0.8, 0.6]) / np.linalg.norm([1.0, -0.8, 0.6]) * 1.5 * reach
        viewer["/Cameras/default/rotated/<object>"].set_property("position", [eye[0], eye[2], -eye[1]])
        self.pose(frames.q[0], frames.q_d[0])
        if path:
            for name, points, color in (("end_effector", run, PATH_COLOR), ("reference", reference, REFERENCE_PATH_COLOR)):
                if name == "reference" and GHOST not in self.bodies:
                    continue
                line = mg.Line(mg.PointsGeometry(points.T.astype(np.float32)), mg.LineBasicMaterial(color=color, linewidth=2))
                viewer["paths"][name].set_object(line)

    def positions(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World positions [m], at each row of ``q``, of the path frame (N, 3) and of
        every joint (N, njoints, 3), from one forward-kinematics pass."""
        model, data = self.robot.model, self.robot.data
        path, joints = np.empty((len(q), 3)), np.empty((len(q), model.njoints, 3))
        for i, row in enumerate(q):
            pin.forwardKinematics(model, data, row)
            path[i] = pin.updateFramePlacement(model, data, self.frame_id).translation
            joints[i] = [placement.translation for placement in data.oMi]
        return path, joints

    def pose(self, q, q_d=None, viewer=None) -> None:
        """Place the robot at q (and the ghost at q_d) in ``viewer`` (default the scene's;
        an animation frame records the placement instead)."""
        for name, body in self.bodies.items():
            body.viewer = self.viewer if viewer is None else viewer
            body.display(q if name == ROBOT else q_d)
            body.viewer = self.viewer

    def animation(self, frames: Frames) -> meshcat.animation.Animation:
        """The run as a meshcat animation, one key per frame."""
        animation = meshcat.animation.Animation(default_framerate=frames.fps)
        for i, (q, q_d) in enumerate(zip(frames.q, frames.q_d)):
            with animation.at_frame(self.viewer, i) as frame:
                self.pose(q, q_d, viewer=frame)
        return animation
