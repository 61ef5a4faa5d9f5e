"""The URDF is checked as a whole robot: each bad file is named, never a run on zeroed values."""

import itertools
import re
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import wbc
from sim.cli import main

TEXT = wbc.jumper.default_urdf_path().read_text()
_counter = itertools.count()


def write(tmp_path, text):
    path = tmp_path / f"robot{next(_counter)}.urdf"  # a new path: load_models caches by path
    path.write_text(text)
    return path


def once(text, old, new):
    assert old in text, old
    return text.replace(old, new, 1)


TREE = once(
    TEXT,
    "</robot>",
    '<link name="arm"><inertial><mass value="1"/>'
    '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>'
    '<joint name="shoulder" type="revolute"><parent link="trunk"/><child link="arm"/>'
    '<axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="10" velocity="5"/></joint></robot>',
)

# (id, the file's text, what the message must name)
PROBES = [
    ("mass-inf", once(TEXT, '<mass value="2.47"/>', '<mass value="inf"/>'), "value='inf'"),
    ("mass-text", once(TEXT, '<mass value="2.47"/>', '<mass value="heavy"/>'), "<mass>"),
    ("mass-zero-segment", once(TEXT, '<mass value="2.47"/>', '<mass value="0"/>'), "mass >= "),
    ("mass-tiny", once(TEXT, '<mass value="2.47"/>', '<mass value="1e-139"/>'), "mass >= "),
    ("iyy-nan", once(TEXT, 'iyy="0.020"', 'iyy="nan"'), "iyy='nan'"),
    ("inertia-negative", once(TEXT, 'iyy="0.020"', 'iyy="-0.020"'), "positive definite"),
    (
        "knee-rolled",
        re.sub(
            r'(<joint name="knee".*?<origin xyz="[^"]*" rpy=")0 0 0',
            r"\g<1>1.5708 0 0",
            TEXT,
            count=1,
            flags=re.S,
        ),
        "rotation about y only",
    ),
    ("tree", TREE, "moving joints"),
    (
        "limits-reversed",
        once(TEXT, 'lower="-0.8727" upper="0.5236"', 'lower="0.5236" upper="-0.8727"'),
        "lower=0.5236 > upper=-0.8727",
    ),
    ("effort-negative", once(TEXT, 'effort="400"', 'effort="-400"'), "effort=-400.0"),
    ("velocity-zero", once(TEXT, 'velocity="25"', 'velocity="0"'), "velocity=0.0"),
    ("out-of-plane", once(TEXT, 'xyz="-0.1443 0 0.080"', 'xyz="-0.1443 0.1 0.080"'), "y = 0"),
    (
        "wrong-parent",
        re.sub(
            r'(<joint name="hip".*?<parent link=")thigh', r"\g<1>shank", TEXT, count=1, flags=re.S
        ),
        "expected thigh -> trunk",
    ),
]


@pytest.mark.parametrize("case, text, named", PROBES, ids=[p[0] for p in PROBES])
def test_bad_urdfs_are_named(tmp_path, capfd, case, text, named):
    path = write(tmp_path, text)
    with pytest.raises(wbc.UrdfError) as err:
        wbc.jumper.load_models(path)
    assert named in str(err.value) and str(path) in str(err.value)
    assert capfd.readouterr().err == ""  # nothing of urdfdom's on the terminal


@pytest.mark.parametrize("case, text, named", PROBES[:3], ids=[p[0] for p in PROBES[:3]])
def test_bad_urdfs_are_one_line_in_the_cli(tmp_path, capfd, case, text, named):
    path = write(tmp_path, text)
    assert main(["simulate", "--urdf", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capfd.readouterr().err
    assert err.count("\n") == 1 and named in err
    assert not (tmp_path / "o").exists()


def test_a_folder_as_urdf_is_named(tmp_path):
    with pytest.raises(wbc.UrdfError, match="is a folder"):
        wbc.jumper.load_models(tmp_path)


def test_a_valid_urdf_loads_without_a_word(tmp_path, capfd):
    models = wbc.jumper.load_models(write(tmp_path, TEXT))
    assert models.mass == pytest.approx(82.25)
    assert capfd.readouterr().err == ""


# the attributes whose values the models read: masses, inertias, origins, axes, limits
_NUMERIC = re.compile(
    r"(<(?:mass|inertia|origin|axis|limit)\b[^>]*?\b(?:value|ixx|ixy|ixz|iyy|iyz|izz|xyz|rpy|"
    r'lower|upper|effort|velocity)=")([^"]*)(")'
)
_SITES = [m.span(2) for m in _NUMERIC.finditer(TEXT)]
BODIES = {"foot": "toe", "shank": "ankle", "thigh": "knee", "trunk": "hip"}


def expected_inertias(text):
    """Each segment's mass, COM and rotational inertia (in its link frame) read from the text."""
    root = ET.fromstring(text)
    out = {}
    for link in root.findall("link"):
        name = link.get("name")
        if name not in BODIES:
            continue
        inertial = link.find("inertial")
        origin = inertial.find("origin")
        xyz = np.array([float(x) for x in origin.get("xyz").split()])
        rpy = np.array([float(x) for x in origin.get("rpy").split()])
        t = inertial.find("inertia")
        xx, xy, xz, yy, yz, zz = (
            float(t.get(k)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        )
        R = pin.rpy.rpyToMatrix(*rpy)
        tensor = R @ np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]) @ R.T
        out[name] = (float(inertial.find("mass").get("value")), xyz, tensor)
    return out


VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64).map(repr),
    st.sampled_from(["inf", "-inf", "nan", "", "abc", "1e400", "-0", "0", "1 2", "0 1 0"]),
    st.tuples(*[st.floats(-3, 3)] * 3).map(lambda v: " ".join(map(repr, v))),
)


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(site=st.sampled_from(_SITES), value=VALUES)
def test_fuzzed_urdfs_load_as_written_or_are_named(tmp_path, capfd, site, value):
    """An attribute replaced by a random value: the file loads a robot whose masses, COMs and
    inertias are the file's (never urdfdom's zeros), or :class:`UrdfError` names an element."""
    a, b = site
    text = TEXT[:a] + value + TEXT[b:]
    path = write(tmp_path, text)
    try:
        models = wbc.jumper.load_models(path)
    except wbc.UrdfError as exc:
        event("refused")
        assert "<" in str(exc) or "model" in str(exc)
        assert capfd.readouterr().err == ""
        return
    event("loaded")
    assert capfd.readouterr().err == ""
    expected = expected_inertias(text)
    model = models.stance
    for link, joint in BODIES.items():
        mass, com, tensor = expected[link]
        inertia = model.inertias[model.getJointId(joint)]  # the heel adds no mass to the foot
        assert inertia.mass == pytest.approx(mass, rel=1e-12)
        np.testing.assert_allclose(inertia.lever, com, atol=1e-12)
        np.testing.assert_allclose(inertia.inertia, tensor, atol=1e-9)
    assert models.mass == pytest.approx(sum(m for m, _, _ in expected.values()), rel=1e-12)
