"""What a message echoes of the user's input is bounded in length and spelled as given;
robot-file values pass the API's checks; a saved Result is read only whole and consistent.

(An outside trial found a 200 kB attribute echoed whole in a 200 000-character message,
``--gain adsmc.delta=1e-400`` answered "got 0.0", a robot file's missing package folder
accepted, and tampered ``.npz`` files raising IndexError or loading with 4 columns for 2
joints.)"""

import io
import json
import zipfile

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import adsmc
from adsmc.checks import SHOWN_LENGTH, shown

from conftest import run_cli

LONG = "x" * 200_000
#: a message may hold two or three echoes and the paths of the files it names
BOUND = 4 * SHOWN_LENGTH + 1000


def test_shown_cuts_a_long_value_and_says_how_long_it_was():
    text = shown(LONG)
    assert len(text) < SHOWN_LENGTH + 40 and text.startswith("'xxx") and text.endswith("(200000 characters)")
    assert shown([LONG] * 3).count("200000 characters") <= 1 and len(shown([LONG] * 3)) < SHOWN_LENGTH + 40
    assert shown("a\nb") == repr("a\nb") and shown(2.5) == "2.5" and shown(np.float64(1.0)) == "1.0"


FIXTURE = adsmc.robots.bundled_dir("urdf") / "paper_2dof.urdf"


def robot_file(tmp_path, extra: str) -> str:
    return f'name = "r"\ndescription = "d"\n[model]\nurdf = "{FIXTURE}"\n{extra}'


SLOTS = {  # where a long value goes: (file name, its text with {x} for the value)
    "robot file key": ("r.toml", lambda x: robot_file(None, f"[scenario]\n{x} = 1\n")),
    "robot file value": ("r.toml", lambda x: robot_file(None, f'[scenario]\nduration = "{x}"\n')),
    "robot file gain": ("r.toml", lambda x: robot_file(None, f'[gains.adsmc]\ndelta = "{x}"\n')),
    "robot file gain name": ("r.toml", lambda x: robot_file(None, f"[gains.adsmc]\n{x} = 1\n")),
    "robot file controller": ("r.toml", lambda x: robot_file(None, f"[gains.{x}]\nc = 1\n")),
    "robot file lock": ("r.toml", lambda x: robot_file(None, f'[model.locked_joints]\n"{x}" = 0.1\n').replace(
        "[model]\n", "[model]\n").replace(f"urdf = \"{FIXTURE}\"\n", f"urdf = \"{FIXTURE}\"\n")),
    "robot file name": ("r.toml", lambda x: robot_file(None, "").replace('name = "r"', f'name = "{x}"')),
    "robot file package dir": ("r.toml", lambda x: robot_file(None, "").replace("[model]\n", f'[model]\npackage_dirs = ["{x}"]\n')),
    "URDF attribute": ("r.urdf", lambda x: FIXTURE.read_text().replace('effort="1.0"', f'effort="{x}"', 1)),
    "URDF joint name in a mimic": ("r.urdf", lambda x: FIXTURE.read_text().replace(
        '<dynamics damping="0.0" friction="0.0"/>', f'<dynamics damping="0.0" friction="0.0"/><mimic joint="{x}"/>', 1)),
    "study key": ("s.toml", lambda x: f'robot = "paper_2dof"\n{x} = 1\n'),
    "study parameter": ("s.toml", lambda x: f'robot = "paper_2dof"\n[parameters]\n{x} = 1\n'),
    "study robot": ("s.toml", lambda x: f'robot = "{x}"\n'),
}


@pytest.mark.parametrize("slot", sorted(SLOTS))
def test_a_200_kb_value_in_any_slot_is_echoed_in_a_bounded_message(tmp_path, slot):
    name, text = SLOTS[slot]
    path = tmp_path / name
    path.write_text(text(LONG))
    command = ["sweep", "PaperTwoDof", "--samples", 1, "--out", tmp_path / "o.csv", "--study", path] if name == "s.toml" \
        else ["run", path, "--duration", 0.01]
    done = run_cli(*command)
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr[:500]
    assert len(done.stderr) < BOUND, (len(done.stderr), done.stderr[:300])


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(value=st.text(min_size=300, max_size=3000), slot=st.sampled_from(sorted(SLOTS)))
def test_any_long_text_in_any_slot_gives_one_bounded_line(tmp_path, value, slot):
    value = value.replace('"', "").replace("\\", "").replace("\n", " ").replace("\r", " ") or "y" * 300
    name, text = SLOTS[slot]
    path = tmp_path / name
    try:
        path.write_text(text(value), encoding="utf-8")
    except UnicodeEncodeError:  # a lone surrogate: no file holds it
        return
    command = ["sweep", "PaperTwoDof", "--samples", 1, "--out", tmp_path / "o.csv", "--study", path] if name == "s.toml" \
        else ["robots", path]
    done = run_cli(*command)
    if done.returncode:
        assert done.returncode == 2 and done.stderr.count("\n") == 1 and len(done.stderr) < BOUND, done.stderr[:300]


@pytest.mark.parametrize("entry, message", [
    ('package_dirs = ["nowhere"]', "key 'model.package_dirs' entry must be a folder, got 'nowhere' (not found)"),
    ('package_dirs = ["r.toml"]', "key 'model.package_dirs' entry must be a folder, got 'r.toml' (a file)"),
])
def test_a_robot_files_package_dirs_are_checked_as_the_apis(tmp_path, entry, message):
    path = tmp_path / "r.toml"
    path.write_text(robot_file(tmp_path, "").replace("[model]\n", f"[model]\n{entry}\n"))
    with pytest.raises(adsmc.RobotFileError) as caught:
        adsmc.load_robot(path)
    assert str(caught.value) == f"{path}: {message}"
    with pytest.raises(adsmc.InputError) as caught:  # the API's own check, the same rule
        adsmc.load_robot("paper_2dof", package_dirs=[tmp_path / entry.split('"')[1]])
    assert str(caught.value).startswith("package_dirs entry must be a folder, got ")


def test_a_long_number_no_double_holds_is_echoed_bounded_on_its_line(tmp_path):
    path = tmp_path / "s.toml"
    number = "1" * 5000 + "e-9000"
    path.write_text(f'robot = "paper_2dof"\n# 1e-400 in a comment is no number\n[parameters]\nmass = 0.1\nd1_scale = [1.0, {number}]\n')
    with pytest.raises(adsmc.StudyError) as caught:
        adsmc.Study.from_file(path)
    assert str(caught.value) == (f"{path}: line 5: {number[:200]}... (5006 characters) is below the smallest number a double "
                                 "holds (it would be read as 0.0)")


@pytest.mark.parametrize("number, said", [("1e-400", "below the smallest"), ("1e400", "beyond the largest"),
                                          ("-2.5e-330", "below the smallest")])
def test_a_number_no_double_holds_is_refused_as_written_in_files_and_on_the_command_line(tmp_path, number, said):
    path = tmp_path / "s.toml"
    path.write_text(f'robot = "paper_2dof"\nduration = {number}\n')
    with pytest.raises(adsmc.StudyError) as caught:
        adsmc.Study.from_file(path)
    assert str(caught.value).startswith(f"{path}: line 2: {number} is {said} number a double holds")
    done = run_cli("run", "paper_2dof", f"--duration={number}")
    assert done.returncode == 2 and f"got {number!r}" in done.stderr
    assert adsmc.checks.float_text("0.0e-999") == 0.0 and adsmc.checks.float_text("-inf") == -np.inf  # zero and inf as written


# -- load_result -----------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def saved(tmp_path_factory, ):
    robot = adsmc.load_robot("paper_2dof")
    result = adsmc.simulate(robot, adsmc.ADSMC(robot), adsmc.Sinusoid(robot.home, 0.3, 0.5), 0.02)
    path = tmp_path_factory.mktemp("saved") / "r.npz"
    result.save(path)
    return path


def archive(path) -> dict:
    with np.load(path, allow_pickle=False) as data:
        return {name: data[name] for name in data.files}


def write_archive(path, arrays: dict) -> None:
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    path.write_bytes(buffer.getvalue())


def meta_of(arrays) -> dict:
    return json.loads(bytes(arrays["meta"]).decode())


def with_meta(arrays, change) -> dict:
    meta = meta_of(arrays)
    change(meta)
    return {**arrays, "meta": np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)}


@pytest.mark.parametrize("tamper, message", [
    (lambda a: {**a, "q": a["q"][:, :1]}, "its arrays do not fit one another (q has shape (21, 1); 2 joints)"),
    (lambda a: {**a, "tau": np.hstack([a["tau"], a["tau"]])}, "its arrays do not fit one another (tau has shape (21, 4)"),
    (lambda a: {**a, "t": a["t"][:-1]}, "its arrays do not fit one another"),
    (lambda a: {**a, "t": np.float64(1.0)}, "its arrays do not fit one another"),
    (lambda a: {**a, "e": a["e"].astype(np.int64)}, "its arrays are not float arrays"),
    (lambda a: {**a, "v": np.full_like(a["v"], np.nan)}, "its arrays hold numbers that are not finite"),
    (lambda a: {k: v for k, v in a.items() if k != "d_true"}, "it has some of d_hat, d_true, gamma_hat"),
    (lambda a: {k: v for k, v in a.items() if k != "effort_limit"}, "it has some of lower_limit, upper_limit"),
    (lambda a: {**a, "effort_limit": a["effort_limit"][:1]}, "its arrays do not fit one another (effort_limit has shape (1,)"),
    (lambda a: with_meta(a, lambda m: m.update(joint_names=["a", "b", "c"], joint_units=["rad"] * 3)),
     "its arrays do not fit one another"),
    (lambda a: with_meta(a, lambda m: m.update(joint_names=[1, 2])), "its joint_names are not a list of names"),
    (lambda a: with_meta(a, lambda m: m.update(dt=-1)), "its dt is not a number > 0 [s], got -1"),
    (lambda a: with_meta(a, lambda m: m.update(info=[])), "its info is not a dict"),
    (lambda a: with_meta(a, lambda m: m.update(joint_names=["a", "a"])), "its joint_names name a joint twice: ['a', 'a']"),
    (lambda a: {**a, "t": a["t"][::-1].copy()}, "its times t do not increase"),
    (lambda a: {**a, "lower_limit": a["upper_limit"] + 1.0}, "its limits are not limits"),
    (lambda a: {**a, "effort_limit": -a["effort_limit"]}, "its limits are not limits"),
    (lambda a: {**a, "upper_limit": np.full_like(a["upper_limit"], -np.inf)}, "its limits are not limits"),
])
def test_a_tampered_result_is_refused_saying_what_does_not_fit(saved, tmp_path, tamper, message):
    path = tmp_path / "t.npz"
    write_archive(path, tamper(archive(saved)))
    with pytest.raises(adsmc.InputError) as caught:
        adsmc.load_result(path)
    assert str(caught.value).startswith(f"{path} is not a saved adsmc Result: {message}"), str(caught.value)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_any_damage_to_a_saved_result_gives_an_input_error_or_a_consistent_result(saved, tmp_path, data):
    raw = bytearray(saved.read_bytes())
    how = data.draw(st.sampled_from(["flip", "truncate", "array", "drop"]))
    path = tmp_path / "d.npz"
    if how == "flip":
        for _ in range(data.draw(st.integers(1, 8))):
            raw[data.draw(st.integers(0, len(raw) - 1))] ^= data.draw(st.integers(1, 255))
        path.write_bytes(bytes(raw))
    elif how == "truncate":
        path.write_bytes(bytes(raw[: data.draw(st.integers(0, len(raw) - 1))]))
    else:
        arrays = archive(saved)
        name = data.draw(st.sampled_from(sorted(arrays)))
        if how == "drop":
            del arrays[name]
        else:
            shape = data.draw(st.lists(st.integers(0, 25), max_size=3))
            kind = data.draw(st.sampled_from([np.float64, np.float32, np.int8, np.bool_, np.complex128]))
            arrays[name] = np.zeros(shape, dtype=kind)
        write_archive(path, arrays)
    try:
        result = adsmc.load_result(path)
    except adsmc.InputError:
        return
    n = len(result.joint_names)  # what loaded is whole: every array fits the others
    assert result.v.shape == result.tau.shape == result.e.shape == (result.t.size, n)
    assert result.q.shape == result.q_d.shape and result.q.shape[0] == result.t.size
    assert np.isfinite(result.metrics()["rmse"]).all()


def test_a_file_that_is_no_zip_or_holds_a_pickle_is_refused(saved, tmp_path):
    path = tmp_path / "p.npz"
    arrays = archive(saved)
    buffer = io.BytesIO()
    np.savez(buffer, **{**arrays, "q": np.array([object()], dtype=object)})
    path.write_bytes(buffer.getvalue())
    with pytest.raises(adsmc.InputError, match="is not a saved adsmc Result: "):
        adsmc.load_result(path)
    with zipfile.ZipFile(tmp_path / "z.npz", "w") as empty:
        empty.writestr("nothing.txt", "x")
    with pytest.raises(adsmc.InputError, match="is not a saved adsmc Result"):
        adsmc.load_result(tmp_path / "z.npz")
