"""Names are data (robot files, URDFs): the figures (plot_result, plot_comparison,
plot_sweep) draw every text that comes from them (joint, robot and controller names,
titles, the gains caption, legends, tick labels, units) as the text itself, never as
mathtext, whatever it holds ($, \\, {, ^, _, unicode, nothing): the figure saves to PNG,
each name is a drawn Text as given, and every text adsmc drew says so (parse_math off),
also when the figure is drawn again later, in matplotlib's default settings."""

import dataclasses
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from matplotlib.text import Text

import adsmc
from adsmc.plots import plot_comparison, plot_result, plot_sweep, save_figure
from adsmc.studies.sweeps import Study, SweepResult

URDF = Path(__file__).resolve().parents[1] / "urdf" / "paper_2dof.urdf"
#: names matplotlib reads as mathtext (and fails on, or renders as math), escapes, or
#: leaves out (a legend label starting with "_"), and merely odd ones
HOSTILE = ["a$\\foo{$b", "$x^2$", "$", "$$", "\\$ {^_} \\", "", "é Ω 日本 😀", "a\nb", "_hidden"]
NAMES = st.text(st.one_of(st.sampled_from("$\\{}^_"), st.characters()), max_size=12)
FIGURES = settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
# a name's control characters have no glyph: matplotlib warns and draws a box
pytestmark = pytest.mark.filterwarnings("ignore:Glyph .* missing from font:UserWarning")


@pytest.fixture(scope="module")
def run(fixture_robot):
    """A short ADSMC run of the paper's arm (an observer: the D row and its legend)."""
    reference = adsmc.Sinusoid(fixture_robot.home, 0.5, 0.25, robot=fixture_robot)
    return adsmc.simulate(fixture_robot, adsmc.ADSMC(fixture_robot), reference, 0.05)


def texts(figure) -> dict[str, list[Text]]:
    """The figure's Texts by what they say, matplotlib's tick numbers (tick labels and
    the axes' offsets, which adsmc does not write) left out."""
    numbers = set()
    for axes in figure.findobj(lambda artist: hasattr(artist, "xaxis")):
        for axis in (axes.xaxis, axes.yaxis):
            numbers.add(axis.offsetText)
            numbers.update(label for tick in (*axis.majorTicks, *axis.minorTicks) for label in (tick.label1, tick.label2))
    drawn = {}
    for text in figure.findobj(Text):
        if text not in numbers:
            drawn.setdefault(text.get_text(), []).append(text)
    return drawn


def assert_drawn_as_given(figure, path, names, again: bool = False) -> None:
    """``figure`` saves to PNG at ``path``, each of ``names`` is a drawn Text as given,
    and no text adsmc wrote is parsed as mathtext; ``again``: also once drawn again,
    larger (more ticks), after adsmc is done with it."""
    save_figure(figure, path)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    if again:
        figure.set_size_inches(figure.get_size_inches() * 1.5)
        figure.savefig(path.with_suffix(".again.png"), dpi=40)
    drawn = texts(figure)
    for name in names:
        assert name in drawn, (name, sorted(drawn))
    assert not [text.get_text() for same in drawn.values() for text in same if text.get_text() and text.get_parse_math()]


def result_named(run, joints, robot="robot", controller="ADSMC", mode="mode"):
    return dataclasses.replace(run, joint_names=tuple(joints), robot=robot, controller=controller, mode=mode)


def sweep_named(joints, robot="robot", unit="rad") -> SweepResult:
    """A study's table made by hand: 3 samples of adsmc and smc, one RMSE per joint."""
    study = Study(robot or "r", controllers=("adsmc", "smc"))
    columns = ["sample", "controller", "error", "flags", *(f"rmse_{joint}" for joint in joints)]
    rows = [{"sample": sample, "controller": controller, "error": "", "flags": "",
             **{f"rmse_{joint}": 0.01 * (sample + j + 1) for j, joint in enumerate(joints)}}
            for sample in range(3) for controller in study.controllers]
    result = SweepResult(study, 0, columns, rows, tuple(joints))
    result.metadata["units"] = dict.fromkeys(joints, unit)
    return result


@pytest.mark.parametrize("name", [pytest.param(name, marks=[] if i < 1 else [pytest.mark.slow]) for i, name in enumerate(HOSTILE)])
def test_every_figure_draws_names_as_given(run, tmp_path, name):
    named = result_named(run, [name, "elbow"], robot=name, controller=name, mode=name)
    named.info["gains"] = {name: 1.0}
    figure = plot_result(named, joints=[name])  # picked by its name
    assert_drawn_as_given(figure, tmp_path / "run.png", [name, f"{name} on {name} ({name})", "q_d", "D_hat"])
    other = dataclasses.replace(named, info={"gains": {"kp": 2.0}})
    figure = plot_comparison({name: named, "other": other}, joints=[0])
    assert_drawn_as_given(figure, tmp_path / "comparison.png",
                          [name, f"D_hat {name}", f"{name}, other on {name}", f"gains: {name}: {name}=1; other: kp=2"])
    figure = plot_sweep(sweep_named([name], robot=name, unit=name))
    assert_drawn_as_given(figure, tmp_path / "sweep.png", [name, f"RMSE [{name}]", f"{name or 'r'}: 3 samples of the base scenario"],
                          again=True)
    controllers = figure.axes[0].get_xticklabels()
    assert [label.get_text() for label in controllers] == ["adsmc", "smc"]
    assert not any(label.get_parse_math() for label in controllers)  # tick labels that adsmc writes


@FIGURES
@pytest.mark.slow
@given(joint=NAMES, robot=NAMES, controller=NAMES)
def test_any_names_are_drawn_as_given_in_every_figure(run, tmp_path, joint, robot, controller):
    named = result_named(run, [joint, "elbow"], robot=robot, controller=controller)
    figure = plot_result(named, joints=[0])
    assert_drawn_as_given(figure, tmp_path / "run.png", [joint, f"{controller} on {robot} (mode)"])
    figure = plot_comparison({controller: named}, title=robot, joints=[0])
    assert_drawn_as_given(figure, tmp_path / "comparison.png", [joint, controller, f"D_hat {controller}", robot])
    figure = plot_sweep(sweep_named([joint], robot=robot, unit=controller))
    assert_drawn_as_given(figure, tmp_path / "sweep.png", [joint, f"RMSE [{controller}]"])


@pytest.mark.slow
def test_a_urdf_whose_joints_read_as_mathtext_draws_them_as_given(tmp_path):
    name = "a$\\foo{$b"
    (tmp_path / "arm.urdf").write_text(URDF.read_text().replace('"base_yaw"', f'"{name}"'))
    robot = adsmc.load_robot(tmp_path / "arm.urdf")
    assert robot.joint_names[0] == name
    result = adsmc.simulate(robot, adsmc.ADSMC(robot), adsmc.Sinusoid(robot.home, 0.5, 0.25, robot=robot), 0.05)
    assert_drawn_as_given(result.plot(), tmp_path / "run.png", [name, "elbow"], again=True)
