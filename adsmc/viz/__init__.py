"""Playback of a run in the browser through Meshcat: :func:`show` plays it live from a
meshcat server on 127.0.0.1, :func:`export_html` writes one self-contained offline page.

Both draw the robot's visual geometry from its URDF (meshes or primitives, no collision
geometry) on a white background, optionally the reference as a translucent ghost robot
and the end-effector path as a line, and decimate the run to the display rate.
"""

from .html import export_html
from .live import Viewer, ViewerError, show

__all__ = ["Viewer", "ViewerError", "export_html", "show"]
