"""The Meshcat scene of a recorded run, as meshcat commands: the robot's visual geometry,
a white background, a camera fitted to the motion (:func:`framing`), a legend for the
page's overlay (:data:`adsmc.viz.server.OVERLAY_JS`), optionally the reference as a
translucent ghost robot and the end-effector paths as lines -- and the target path of a
task-space reference (:mod:`adsmc.sim.cartesian`) where the run recorded one -- and the
motion itself.

One scene serves both outputs: :mod:`adsmc.viz.live` sends the commands to a meshcat
server, :mod:`adsmc.viz.html` writes them into an offline page. Geometry comes from the
robot's URDF through Pinocchio (``buildGeomFromUrdf``, visual geometry only); meshes are
sent as triangle arrays (vertices float32, faces uint32), far smaller than their COLLADA
files.
"""

from __future__ import annotations

import math
import os
import re
import uuid
import warnings

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
from meshcat.commands import SetObject
from pinocchio.visualize import MeshcatVisualizer
from pinocchio.visualize.meshcat_visualizer import loadMesh

from ..checks import Bound, flag, instance, number, numbers, shown, text
from ..dynamics.robot import RobotDynamics
from ..errors import InputError
from ..native import native_message, native_stderr

__all__ = ["Frames", "RobotScene", "Recorder", "check_flags", "check_ghost", "css_color", "drawn_color", "frames_of", "framing",
           "mesh_files", "visual_model", "y_up"]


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
        raise InputError(f"cannot read the visual geometry of {shown(robot.name)} ({robot.urdf_path or robot.mjcf_path}): "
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
#: default colour (RGB, each in [0, 1]) and opacity of the ghost robot drawn at the reference
GHOST_COLOR, GHOST_OPACITY = (0.2, 0.5, 1.0), 0.3
#: the ghost's material pushes its depth back a little (three.js polygon offset), so that
#: where it coincides with the robot the robot's surface wins every depth test: no z-fighting
GHOST_MATERIAL = {"polygonOffset": True, "polygonOffsetFactor": 1.0, "polygonOffsetUnits": 4.0}
PATH_COLOR = 0xD62728  # the end effector's path
REFERENCE_PATH_COLOR = 0x3366CC  # the same point on the reference
TARGET_PATH_COLOR = 0x2CA02C  # a task-space reference's target (the run's extras' frame_target)
ROBOT, GHOST = "robot", "reference"
UNIT = Bound(0.0, 1.0)  # a colour's channel
OPACITY = Bound(0.0, 1.0, low_open=True)  # a ghost's opacity (0 would be no ghost: ghost=False)

#: meshcat's camera: vertical field of view [deg] (its PerspectiveCamera(75, ...))
FOV = 75.0
#: the page aspect (width / height) the camera is fitted for; the page's overlay zooms out
#: a narrower page so that the fitted view stays whole (a wider one shows more at the sides)
FIT_ASPECT = 4.0 / 3.0
#: the fraction of the page's height or width (whichever binds) the motion spans, leaving a
#: margin on each side for meshcat's controls bar (top) and the legend (bottom)
FILL = 0.85
#: the camera looks at the motion from this direction (from the front right, above; z-up)
VIEW = (1.0, -0.8, 0.6)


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
        color = drawn_color(geometry_object) if color is None else color
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # Pinocchio only warns about a geometry it cannot show
            try:
                super().loadViewerGeometryObject(geometry_object, geometry_type, color)
            except Warning as warning:
                raise InputError(f"cannot show the geometry {shown(geometry_object.name)}: {warning}") from None


def drawn_color(geometry_object: pin.GeometryObject) -> np.ndarray:
    """The RGBA a visual of the robot is drawn in: its own, or :data:`MESH_COLOR` when its
    robot file gives none."""
    return geometry_object.meshColor if geometry_object.overrideMaterial else np.array(MESH_COLOR)


def check_flags(**flags) -> None:
    """Refuse a display option that is not True or False."""
    for name, value in flags.items():
        flag(name, value)


def check_ghost(color, opacity) -> tuple:
    """The ghost's RGBA from ``color`` (3 numbers in [0, 1]) and ``opacity`` (in (0, 1]).

    Raises
    ------
    InputError
        ``ghost_color must be a list of 3 numbers in [0, 1], got ...`` or ``ghost_opacity
        must be a number in (0, 1], got ...``.
    """
    return (*numbers("ghost_color", color, 3, UNIT), number("ghost_opacity", opacity, OPACITY))


def css_color(rgb, opacity: float = 1.0) -> str:
    """``rgb`` (3 numbers in [0, 1], or a 0xRRGGBB int) as CSS, quantized as Pinocchio
    quantizes a material's colour (``int(255 c)``): the colour the page draws."""
    red, green, blue = ((rgb >> 16) & 255, (rgb >> 8) & 255, rgb & 255) if isinstance(rgb, int) else (int(255 * c) for c in rgb)
    return f"#{red:02x}{green:02x}{blue:02x}" if opacity == 1.0 else f"rgba({red}, {green}, {blue}, {opacity:g})"


def framing(points: np.ndarray, view=VIEW, fov: float = FOV, aspect: float = FIT_ASPECT, fill: float = FILL) -> tuple:
    """The orbit centre and the camera's offset from it [m] (z-up world) from which every
    one of ``points`` (N, 3) [m] is in view, their projection centred in the page and
    spanning ``fill`` of its height or width, whichever binds, for a camera looking along
    ``-view`` with a vertical field of view ``fov`` [deg] in a page of ``aspect`` (width /
    height). The orbit centre is at the points' middle depth.

    In the camera's basis (right x, up y, back z), a point is in view within ``fill`` when
    ``|x - cx| <= k (cz - z)`` (``k`` the half-angle's tangent times ``fill``, times
    ``aspect`` across): the least camera depth ``cz`` is exact, then each axis is centred at
    that depth.
    """
    back = np.asarray(view, float) / np.linalg.norm(view)
    right = np.cross([0.0, 0.0, 1.0], back)
    right /= np.linalg.norm(right)
    up = np.cross(back, right)
    x, y, z = points @ right, points @ up, points @ back
    slopes = fill * math.tan(math.radians(fov) / 2) * np.array([aspect, 1.0])
    depth = max(((z + s / k).max() + (z - s / k).max()) / 2 for s, k in zip((x, y), slopes))
    cx, cy = (_centre(s, depth - z) for s in (x, y))
    middle = (z.min() + z.max()) / 2
    return cx * right + cy * up + middle * back, (depth - middle) * back


def _centre(s: np.ndarray, distance: np.ndarray) -> float:
    """The lateral camera position c that centres the projections ``(s - c) / distance``
    (bisection; the difference of the two extremes decreases with c)."""
    low, high = float(s.min()), float(s.max())
    for _ in range(60):
        c = (low + high) / 2
        low, high = (c, high) if ((s - c) / distance).max() > ((c - s) / distance).max() else (low, c)
    return (low + high) / 2


def y_up(point) -> list:
    """A z-up point [m] as meshcat's camera and three.js's world take it: y-up, [x, z, -y]."""
    return [float(point[0]), float(point[2]), -float(point[1])]


class _Styled:
    """A meshcat window that adds ``material`` (three.js material properties) to the
    material of every mesh set through it, and sends on to ``window``."""

    def __init__(self, window, material: dict):
        self.window, self.material = window, material

    def send(self, command) -> None:
        if isinstance(command, SetObject) and isinstance(command.object, mg.Mesh):
            command.object.material.properties.update(self.material)
        self.window.send(command)


class Frames:
    """The samples of a run shown on screen: times [s] from 0 at ``fps`` frames per second
    (decimated from the recorded rate), q, q_d at those times, the controller's name and
    ``target``, a task-space reference's target position at those times ((N, 3) [m],
    world), or None."""

    def __init__(self, t: np.ndarray, q: np.ndarray, q_d: np.ndarray, fps: float, controller: str,
                 target: np.ndarray | None = None):
        self.t, self.q, self.q_d, self.fps, self.controller, self.target = t, q, q_d, fps, controller, target


def frames_of(robot: RobotDynamics, result, fps: float = 30.0) -> Frames:
    """The run ``result`` of ``robot``, one sample per display frame (the nearest recorded
    one), with the target of a task-space reference where ``result.extras`` has
    ``frame_target``."""
    instance("robot", robot, RobotDynamics, "an adsmc RobotDynamics (adsmc.load_robot)")
    if robot.urdf_path is None and robot.mjcf_path is None:
        raise InputError(f"robot {shown(robot.name)} has no URDF or MJCF, so no geometry to show")
    for name in ("t", "q", "q_d"):
        if not isinstance(getattr(result, name, None), np.ndarray):
            raise InputError(f"result must be an adsmc Result (adsmc.simulate), got {type(result).__name__}")
    if result.q.shape[1] != robot.nq:
        raise InputError(f"the result has {result.q.shape[1]} coordinates per sample, robot {shown(robot.name)} has nq = {robot.nq}")
    fps = number("fps", fps, FPS, "frames/s")
    t = result.t - result.t[0]
    on_screen = np.arange(0.0, t[-1] + 0.5 / fps, 1.0 / fps)
    index = np.rint(np.interp(on_screen, t, np.arange(t.size))).astype(int)  # the nearest recorded sample
    target = getattr(result, "extras", {}).get("frame_target")
    if target is not None and (not isinstance(target, np.ndarray) or target.shape != (t.size, 3)):
        raise InputError(f"the result's extra 'frame_target' must have shape ({t.size}, 3) (one position per sample), got "
                         f"{f'shape {target.shape}' if isinstance(target, np.ndarray) else type(target).__name__}")
    return Frames(on_screen, result.q[index], result.q_d[index], fps, str(result.controller),
                  None if target is None else target[index])


class RobotScene:
    """The scene of ``robot`` drawn into ``viewer`` (a ``meshcat.Visualizer``): the robot
    under ``robot/``, the ghost under ``reference/``, paths under ``paths/``, the legend's
    content on ``/Legend``.

    frame : the frame whose path is drawn (default: the model's last frame, e.g. UR5's tool0).
    ghost_color, ghost_opacity : the ghost's colour (RGB, each in [0, 1]) and opacity (in
        (0, 1]); its material carries :data:`GHOST_MATERIAL`, so that it never z-fights
        with the robot where the two coincide.
    """

    def __init__(self, viewer: meshcat.Visualizer, robot: RobotDynamics, ghost: bool = True, frame: str | None = None,
                 ghost_color=GHOST_COLOR, ghost_opacity: float = GHOST_OPACITY):
        self.viewer, self.robot = viewer, robot
        self.ghost_rgba = check_ghost(ghost_color, ghost_opacity)
        frame = robot.last_frame if frame is None else text("frame", frame)
        if not robot.model.existFrame(frame):
            raise InputError(f"robot {shown(robot.name)} has no frame {shown(frame)}")
        self.frame_id = robot.model.getFrameId(frame)
        self.visual_model = visual_model(robot)
        self.visual_data = pin.GeometryData(self.visual_model)
        self.bodies = {ROBOT: self._load(ROBOT, None, viewer.window)}
        if ghost:
            self.bodies[GHOST] = self._load(GHOST, np.array(self.ghost_rgba), _Styled(viewer.window, GHOST_MATERIAL))

    def _load(self, root: str, color, window) -> _Geometry:
        body = _Geometry(self.robot.model, None, self.visual_model)
        body.initViewer(viewer=meshcat.Visualizer(window=window))
        body.loadViewerModel(rootNodeName=root, visual_color=color)
        body.viewer = self.viewer
        return body

    @property
    def vertices(self) -> int:
        """Vertices of one copy of the robot's visual meshes (primitives count none)."""
        return sum(g.geometry.num_vertices for g in self.visual_model.geometryObjects if hasattr(g.geometry, "num_vertices"))

    def stage(self, frames: Frames, path: bool = True) -> None:
        """White background (meshcat's world axes hidden, its grid kept), the first pose,
        the end-effector paths (run and reference) and the target path where ``frames``
        have one when ``path``, the legend of what is drawn, and a camera fitted to all
        of it over every frame of ``frames`` (:meth:`sweep`, :meth:`aim`)."""
        viewer = self.viewer
        for side in ("top_color", "bottom_color"):
            viewer["/Background"].set_property(side, [1.0, 1.0, 1.0])
        viewer["/Axes"].set_property("visible", False)  # red, green and blue lines like the paths, in no legend
        (run, robot), (reference, ghost) = self.sweep(frames.q), self.sweep(frames.q_d)
        self.pose(frames.q[0], frames.q_d[0])
        lines = {"end_effector": ("actual path", run, PATH_COLOR)} if path else {}
        if path and GHOST in self.bodies:
            lines["reference"] = ("reference path", reference, REFERENCE_PATH_COLOR)
        if path and frames.target is not None:
            lines["target"] = ("target path", frames.target, TARGET_PATH_COLOR)
        for name, (_, points, color) in lines.items():
            line = mg.Line(mg.PointsGeometry(points.T.astype(np.float32)), mg.LineBasicMaterial(color=color, linewidth=2))
            viewer["paths"][name].set_object(line)
        viewer["/Legend"].set_property("legend", self.legend(frames.controller, [(label, color) for label, _, color in lines.values()]))
        self.aim(np.concatenate([robot] + ([ghost] if GHOST in self.bodies else []) + [points for _, points, _ in lines.values()]))

    def legend(self, controller: str, lines: list) -> dict:
        """What the page's legend says: the ``controller``'s name and one entry per thing
        drawn (label, CSS colours, ``solid`` or ``line``): the robot with each of its
        colours, the ghost, and ``lines`` ((label, 0xRRGGBB) pairs)."""
        robot = dict.fromkeys(css_color(drawn_color(g)[:3]) for g in self.visual_model.geometryObjects)
        entries = [{"label": "robot", "colors": list(robot), "kind": "solid"}]
        if GHOST in self.bodies:
            ghost = css_color(self.ghost_rgba[:3], self.ghost_rgba[3])
            entries.append({"label": "reference (ghost)", "colors": [ghost], "kind": "solid"})
        entries += [{"label": label, "colors": [css_color(color)], "kind": "line"} for label, color in lines]
        return {"controller": controller, "entries": entries}

    def aim(self, points: np.ndarray) -> None:
        """Fit the camera to ``points`` (N, 3) [m] (:func:`framing`). Its node is the
        world's, y-up; meshcat's orbit controls look at their target in the world, which
        only the page's overlay can set (``orbit_target``), and the overlay keeps the view
        whole in a page narrower than ``fitted_aspect``."""
        target, offset = framing(points)
        camera = self.viewer["/Cameras/default/rotated/<object>"]
        camera.set_property("position", y_up(target + offset))
        camera.set_property("orbit_target", y_up(target))
        camera.set_property("fitted_aspect", FIT_ASPECT)

    def show_time(self, t: float) -> None:
        """Say ``t`` [s] in the legend (live; the offline page reads its animation's time)."""
        self.viewer["/Legend"].set_property("time", float(t))

    def sweep(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World positions [m], over the rows of ``q``, of the path frame (N, 3) and of the
        corners of every visual's bounding box (N * 8 * visuals, 3), from one
        forward-kinematics pass per row."""
        model, data, geometries = self.robot.model, self.robot.data, self.visual_model.geometryObjects
        corners = []
        for g in geometries:
            g.geometry.computeLocalAABB()
            box = np.array([g.geometry.aabb_local.min_, g.geometry.aabb_local.max_]) * g.meshScale
            corners.append(np.array(np.meshgrid(*box.T)).reshape(3, -1))  # (3, 8)
        path, boxes = np.empty((len(q), 3)), np.empty((len(q), len(geometries), 8, 3))
        for i, row in enumerate(q):
            pin.forwardKinematics(model, data, row)
            path[i] = pin.updateFramePlacement(model, data, self.frame_id).translation
            pin.updateGeometryPlacements(model, data, self.visual_model, self.visual_data)
            for j, placement in enumerate(self.visual_data.oMg):
                boxes[i, j] = (placement.rotation @ corners[j]).T + placement.translation
        return path, boxes.reshape(-1, 3)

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
