"""The URDF checks (adsmc.robots.urdf) against urdfdom itself: every number spelling is
read the same by both (a corpus, and hypothesis strings), and a model that is not
physical -- or that Pinocchio would change silently -- is refused, never loaded."""

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import adsmc
from adsmc.robots.urdf import urdfdom_numbers

LIMIT = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'
JOINT = '<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>{limit}{extra}</joint>'
INERTIAL = ('<inertial><origin xyz="{xyz}" rpy="0 0 0"/><mass value="{mass}"/>'
            '<inertia ixx="{ixx}" ixy="0" ixz="0" iyy="0.3" iyz="0" izz="0.3"/></inertial>')


def urdf(mass="1", ixx="0.2", xyz="0.1 0.2 0.3", limit=LIMIT, extra="", inertial=None, second=""):
    body = INERTIAL.format(mass=mass, ixx=ixx, xyz=xyz) if inertial is None else inertial
    return f'<robot name="r"><link name="a"/><link name="b">{body}</link>{JOINT.format(limit=limit, extra=extra)}{second}</robot>'


def urdfdom_reads(attribute: str, spelling: str) -> list | None:
    """What urdfdom (through Pinocchio, without adsmc's checks) reads for ``attribute``
    spelled so, or None where it drops the element or refuses the file."""
    text = urdf(**{attribute: spelling}) if attribute != "effort" else urdf(limit=LIMIT.replace('effort="1"', f'effort="{spelling}"'))
    try:
        model = pin.buildModelFromXML(text)
    except (ValueError, RuntimeError):
        return None
    body = model.inertias[1]
    if body.mass == 0 or (attribute == "ixx" and body.inertia[0, 0] == 0):  # urdfdom dropped or zeroed it
        return None
    return {"mass": [body.mass], "ixx": [body.inertia[0, 0]], "xyz": list(body.lever),
            "effort": [model.effortLimit[0]]}[attribute]


#: spellings of numbers, including every kind on which Python's float() and C++'s
#: istream disagree (underscores, other digits, inf, nan, white space after, hex, overflow)
SPELLINGS = ["2.5", " 2.5", "\t2.5", "2.5 ", "2.5\t", "2.5\n", "+2.5", "2.5e0", "2.5E+0", ".5", "5.", "25e-1", "+.5e1",
             "0000002", "1.e1", "2_5", "inf", "-inf", "nan", "0x10", "1e", "1e+", "e5", "2.5f", "2,5", "1.2.3", "", " ",
             "１", "٣", "−1", "1e400", "1.8e308", "1e308", "4.9e-324"]
VECTORS = ["0.1 0.2 0.3", " 0.1 0.2 0.3 ", "0.1  0.2 0.3", "0.1\t0.2 0.3", "\t0.1 0.2 0.3", "0.1 0.2 0.3\t", "0.1,0.2,0.3",
           "0.1 0.2", "0.1 0.2 0.3 0.4", "0.1 0.2 0.3\n", "0.1 2_0 0.3", "0.1 inf 0.3", "1e-1 +2e-1 .3"]


def agree(attribute, spelling, count):
    ours = urdfdom_numbers(spelling, count)
    theirs = urdfdom_reads(attribute, spelling)
    if ours is None:
        return theirs is None
    if theirs is None and attribute == "ixx" and abs(ours[0]) < 1e-15:
        return True  # read, then rounded to 0 beside iyy = 0.3: it cannot be told from a dropped one
    # Pinocchio moves the inertia to the body frame and back: ixx comes back rounded at
    # the scale of the other entries (1e-4 as 1e-4 - 1.1e-17 beside iyy = 0.3)
    return theirs is not None and np.allclose(theirs, ours, rtol=1e-15, atol=1e-15)


@pytest.mark.parametrize("attribute", ["mass", "ixx", "effort"])
@pytest.mark.parametrize("spelling", SPELLINGS)
def test_a_number_is_read_as_urdfdom_reads_it(attribute, spelling):
    value = urdfdom_numbers(spelling, 1)
    if attribute in ("mass", "ixx") and value is not None and value[0] < 1e-300:
        pytest.skip(f"a {attribute} of {value[0]:g} cannot be told from a dropped one")
    assert agree(attribute, spelling, 1), (attribute, spelling)


@pytest.mark.parametrize("spelling", VECTORS)
def test_a_vector_is_read_as_urdfdom_reads_it(spelling):
    assert agree("xyz", spelling, 3), spelling


@settings(max_examples=150, deadline=None)
@given(st.text(alphabet="0123456789+-.eE _\t\n,x\u0663", max_size=8))
def test_any_spelling_is_read_as_urdfdom_reads_it(spelling):
    """Where adsmc and urdfdom disagreed, a mass urdfdom could not read loaded as 0."""
    value = urdfdom_numbers(spelling, 1)
    if value is None or value[0] >= 1e-300:  # a mass or ixx of 0 cannot be told from a dropped one
        assert agree("mass", spelling, 1)
        assert agree("ixx", spelling, 1)
    if value is None or value[0] >= 0:  # Pinocchio keeps no negative effort limit (adsmc refuses one)
        assert agree("effort", spelling, 1)


def test_a_number_urdfdom_would_drop_is_refused_by_name(tmp_path):
    path = tmp_path / "r.urdf"
    path.write_text(urdf(mass="2_5"))
    with pytest.raises(adsmc.ModelError) as caught:
        adsmc.load_robot(path)
    assert str(caught.value).startswith(f"{path}: link 'b': <mass value='2_5'> must be 1 finite number as urdfdom reads them")


@pytest.mark.parametrize(
    "text, fragment",
    [
        (urdf(mass="-1"), "link 'b': mass -1 kg is negative"),
        (urdf(inertial='<inertial><mass value="0"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>'),
         "link 'b': mass 0 with a rotational inertia"),
        (urdf(ixx="-0.2"), "link 'b': the inertia is not positive semi-definite: principal moments [-0.2, 0.3, 0.3]"),
        (urdf(inertial='<inertial><mass value="1"/><inertia ixx="0.1" ixy="0.2" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>'
                       '</inertial>'), "link 'b': the inertia is not positive semi-definite"),
        (urdf(ixx="0.7"), "link 'b': the principal moments [0.3, 0.3, 0.7] kg·m² break the triangle inequality (0.7 > 0.3 + 0.3)"),
        (urdf(limit='<limit lower="1" upper="-1" effort="1" velocity="1"/>'), "joint 'j': its lower limit 1 is above its upper limit -1"),
        (urdf(limit='<limit lower="-1" upper="1" effort="-5" velocity="1"/>'), "joint 'j': <limit effort='-5'> must be >= 0"),
        (urdf(limit='<limit lower="-1" upper="1" effort="1" velocity="-1"/>'), "joint 'j': <limit velocity='-1'> must be >= 0"),
        (urdf(second='<link name="c">' + INERTIAL.format(mass=1, ixx=0.2, xyz="0 0 0") + '</link><joint name="k" type="revolute">'
              '<parent link="b"/><child link="c"/><axis xyz="0 0 1"/>' + LIMIT + '<mimic joint="m" multiplier="2"/></joint>'),
         "joint 'k' mimics joint 'm', which the URDF does not have"),
        (urdf().replace('joint name="j"', 'joint name="universe"'),  # Pinocchio's frames would name it twice
         "joint 'universe' has the name Pinocchio gives the world; rename it"),
    ],
    ids=["negative mass", "massless with inertia", "negative moment", "indefinite product of inertia", "triangle inequality",
         "lower above upper", "negative effort", "negative velocity", "mimic of no joint", "joint named universe"],
)
def test_a_model_that_is_not_physical_or_would_change_is_refused(tmp_path, text, fragment):
    path = tmp_path / "r.urdf"
    path.write_text(text)
    with pytest.raises(adsmc.ModelError) as caught:
        adsmc.load_robot(path)
    assert str(caught.value).startswith(f"{path}: {fragment}"), str(caught.value)
    assert isinstance(caught.value, ValueError)


def test_within_the_tolerance_and_as_a_point_mass_a_body_is_physical(tmp_path):
    """Principal moments on the triangle's edge (a flat plate: izz = ixx + iyy), rounding
    below zero and a point mass (zero inertia) are bodies; the model loads."""
    path = tmp_path / "r.urdf"
    for inertial in (INERTIAL.format(mass=1, ixx=0.6, xyz="0 0 0"),
                     '<inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="-1e-14"/></inertial>'):
        path.write_text(urdf(inertial=inertial, second='<link name="c"><inertial><mass value="2"/><inertia ixx="0" ixy="0" '
                             'ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link><joint name="k" type="fixed"><parent link="b"/>'
                             '<child link="c"/><origin xyz="0.5 0 0"/></joint>'))
        assert adsmc.load_robot(path).nv == 1
