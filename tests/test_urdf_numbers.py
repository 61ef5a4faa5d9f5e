"""The URDF's numbers read as urdfdom reads them, and checked as Pinocchio built them (issue 31,
item 3).

Python's ``float()`` took ``"0.136 "``, ``"0.1_36"``, non-ASCII digits; urdfdom refuses them,
prints a line (swallowed) and zeroes the value: a shank ``iyy`` with a trailing space ran and
"landed" with ``iyy = 0``. A subnormal (``1e-320``) urdfdom reads as 0 without a word. An
inertia that breaks the triangle inequality (no body has it) was accepted.
"""

import itertools

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import wbc
from wbc.urdf_check import parse_number

TEXT = wbc.jumper.default_urdf_path().read_text()
_counter = itertools.count()


def write(tmp_path, text):
    path = tmp_path / f"robot{next(_counter)}.urdf"
    path.write_text(text, encoding="utf-8")
    return path


def _limit(model, joint, kind):
    j = model.joints[model.getJointId(joint)]
    array = {
        "lower": model.lowerPositionLimit,
        "upper": model.upperPositionLimit,
        "effort": model.effortLimit,
        "velocity": model.velocityLimit,
    }[kind]
    return float(array[j.idx_v if kind in ("effort", "velocity") else j.idx_q])


KNEE_LIMIT = '<limit lower="-2.3562" upper="0.0" effort="650" velocity="25"/>'
# (the attribute, the text around its value in the file, the value's range where the robot is
# valid, the number the stance model holds for it)
SITES = {
    "shank mass": (
        "value",
        ('<mass value="', "7.07", '"/>\n      <inertia ixx="0.136"'),
        (1e-3, 1e3),
        lambda m: float(m.inertias[m.getJointId("ankle")].mass),
    ),
    "shank iyy": (
        "iyy",
        ('ixx="0.136" ixy="0" ixz="0" iyy="', "0.136", '"'),
        (0.128, 0.1448),  # within the triangle inequality with ixx 0.136, izz 0.0088
        lambda m: float(m.inertias[m.getJointId("ankle")].inertia[1, 1]),
    ),
    "knee lower": (
        "lower",
        ('<limit lower="', "-2.3562", '" upper="0.0" effort="650"'),
        (-3.0, 0.0),
        lambda m: _limit(m, "knee", "lower"),
    ),
    "knee effort": (
        "effort",
        ('<limit lower="-2.3562" upper="0.0" effort="', "650", '" velocity="25"/>'),
        (1e-3, 1e4),
        lambda m: _limit(m, "knee", "effort"),
    ),
}


def spelled(site, text):
    before, value, after = SITES[site][1]
    old = before + value + after
    assert TEXT.count(old) == 1, old
    return TEXT.replace(old, before + text + after)


def _variants(x: float) -> st.SearchStrategy[str]:
    """Spellings of x that urdfdom reads as x."""
    plain = [repr(x), f"{x:.17e}", f"{x:.17E}", f"{x:.17g}"]
    if x >= 0:
        plain += ["+" + repr(x)]
    if repr(x).startswith("0."):
        plain += [repr(x)[1:], "00" + repr(x)]
    return st.sampled_from(plain)


def _broken(text: str) -> st.SearchStrategy[str]:
    """Spellings urdfdom does not read as a number (it zeroes the value, or says nothing)."""
    arabic = text.translate(str.maketrans("0123456789", "٠١٢٣٤٥٦٧٨٩"))
    wide = text.translate(str.maketrans("0123456789", "０１２３４５６７８９"))
    return st.sampled_from(
        [
            text + " ",
            text + "\t",
            " " + text + " ",
            text[:1] + "_" + text[1:],
            arabic if arabic != text else text + "x",
            wide if wide != text else text + "x",
            text + "e",
            text.replace(".", ","),
            "1e-320",
            "-4e-310",
            "1e400",
            "inf",
            "nan",
            "0x1p-3",
            "",
            text + " 1",
        ]
    )


@st.composite
def site_and_spelling(draw):
    site = draw(st.sampled_from(sorted(SITES)))
    lo, hi = SITES[site][2]
    x = draw(st.floats(lo, hi, allow_nan=False, allow_infinity=False))
    text = draw(_variants(x))
    if draw(st.booleans()):
        text = draw(_broken(text))
    return site, text


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(case=site_and_spelling())
def test_an_accepted_spelling_builds_exactly_that_number(tmp_path, capfd, case):
    """A spelling the check accepts builds a Pinocchio model with exactly that number; one it
    refuses is refused with the attribute named (and its text), urdfdom silent on the terminal.
    """
    site, text = case
    attribute, _, _, read = SITES[site]
    path = write(tmp_path, spelled(site, text))
    try:
        models = wbc.jumper.load_models(path)
    except wbc.UrdfError as exc:
        event("refused")
        shown = text.translate({9: 32, 10: 32, 13: 32})  # XML reads a tab in a value as a space
        assert f"{attribute}={shown!r}" in str(exc), (text, str(exc))
        assert parse_number(text) is None or parse_number(text) in (float("inf"), -float("inf"))
        assert capfd.readouterr().err == ""
        return
    event("accepted")
    assert capfd.readouterr().err == ""
    assert read(models.stance) == float(text)  # exactly: never urdfdom's zero


@pytest.mark.parametrize(
    "site, text",
    [
        ("shank iyy", "0.136 "),  # ran and "landed" with iyy = 0
        ("shank iyy", "0.1_36"),
        ("shank iyy", "٠.١٣٦"),
        ("shank mass", "7.07\u00a0"),
        ("knee effort", "6_50"),
        ("knee lower", "-2.3562 "),
    ],
)
def test_spellings_urdfdom_zeroes_are_refused(tmp_path, capfd, site, text):
    attribute = SITES[site][0]
    with pytest.raises(wbc.UrdfError) as info:
        wbc.jumper.load_models(write(tmp_path, spelled(site, text)))
    assert f"{attribute}={text!r}" in str(info.value)
    assert capfd.readouterr().err == ""


def test_a_subnormal_that_urdfdom_reads_as_zero_is_refused(tmp_path):
    text = TEXT.replace('ixx="0.136" ixy="0"', 'ixx="0.136" ixy="1e-320"', 1)
    with pytest.raises(wbc.UrdfError, match="ixy='1e-320'"):
        wbc.jumper.load_models(write(tmp_path, text))


def test_an_inertia_against_the_triangle_inequality_is_refused(tmp_path):
    """Positive definite, yet no body has it: izz above ixx + iyy."""
    text = TEXT.replace(
        'ixx="0.136" ixy="0" ixz="0" iyy="0.136" iyz="0" izz="0.0088"',
        'ixx="0.136" ixy="0" ixz="0" iyy="0.136" iyz="0" izz="0.5"',
        1,
    )
    with pytest.raises(wbc.UrdfError, match="triangle inequality") as info:
        wbc.jumper.load_models(write(tmp_path, text))
    assert "shank" in str(info.value)


def test_the_model_pinocchio_built_is_checked(monkeypatch, tmp_path):
    """The numbers the simulation uses are checked, not only the file's: a model whose shank
    came out massless (as urdfdom's zeroes made it) is refused, naming the link."""
    import pinocchio as pin

    real = pin.buildModelFromXML

    def zeroed(*args, **kwargs):
        model = real(*args, **kwargs)
        joint = model.getJointId("ankle")
        body = model.inertias[joint]
        model.inertias[joint] = pin.Inertia(0.0, body.lever, body.inertia)
        return model

    monkeypatch.setattr(pin, "buildModelFromXML", zeroed)
    with pytest.raises(wbc.UrdfError, match="shank.*as Pinocchio built it"):
        wbc.jumper.load_models(write(tmp_path, TEXT))


def test_an_oversized_urdf_is_refused_before_it_is_parsed(tmp_path):
    from wbc.urdf_check import MAX_URDF_BYTES

    big = TEXT.replace("</robot>", "<!--" + "x" * MAX_URDF_BYTES + "--></robot>")
    with pytest.raises(wbc.UrdfError, match="larger than"):
        wbc.jumper.load_models(write(tmp_path, big))


def test_a_fifo_or_a_link_loop_as_urdf_is_named_for_what_it_is(tmp_path):
    import os

    fifo = tmp_path / "robot.urdf"
    os.mkfifo(fifo)
    with pytest.raises(wbc.UrdfError, match="not a regular file"):  # not "does not exist"
        wbc.jumper.load_models(fifo)
    loop = tmp_path / "loop.urdf"
    os.symlink(loop, loop)
    with pytest.raises(wbc.UrdfError) as info:  # a RuntimeError's traceback before
        wbc.jumper.load_models(loop)
    assert str(loop) in str(info.value)
