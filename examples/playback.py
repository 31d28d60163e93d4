"""Watch a run in the browser, both ways: an offline HTML file per robot (the paper's arm
and UR5), and, with --live, UR5's run played live from a meshcat server on 127.0.0.1.

Run: python examples/playback.py [--live] [--out DIR]
"""

import argparse
from pathlib import Path

import adsmc
import adsmc.viz

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--live", action="store_true", help="then play UR5's run live (Ctrl-C stops)")
parser.add_argument("--out", default="adsmc-playback", help="folder for the HTML files (default ./adsmc-playback)")
args = parser.parse_args()
Path(args.out).mkdir(exist_ok=True)

for name in ("paper_2dof", "ur5"):
    robot = adsmc.load_robot(name)
    reference = adsmc.Sinusoid(robot.home, amplitude=0.5, frequency=0.25, robot=robot)
    result = adsmc.simulate(robot, adsmc.ADSMC(robot), reference, 4.0, q0=robot.home + 0.1)
    page = adsmc.viz.export_html(robot, result, Path(args.out) / f"{name}.html")  # ghost = the reference
    print(f"{name}: open {page.resolve().as_uri()} (append #t=1.5 to open paused at 1.5 s)")

if args.live:
    adsmc.viz.show(robot, result, speed=0.5, loop=True, open_browser=True)  # the last run: UR5's
