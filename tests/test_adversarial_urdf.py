"""Adversarial URDF input: a corpus of broken and odd files, encodings, sizes, and a fuzzer.

Each fixture in ``fixtures/adversarial`` is either refused with a robokin error whose type and
words name the problem (and, where there is one, the offending element), or loads with results
checked against values written by hand in the fixture. Variants that depend on bytes (encodings,
size, nesting depth) are generated here. The fuzzer mutates the bundled robots and small random
URDFs and checks that only :class:`robokin.RobokinError` ever escapes ``Chain.from_urdf``, and
that every chain it loads has finite forward kinematics and Jacobians.
"""

from __future__ import annotations

import math
import re
import time
import tracemalloc
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from lxml import etree
from scipy.spatial.transform import Rotation

import robokin
from robokin import Chain, RobokinError, UnsupportedJointError, URDFError, XacroError

CORPUS = Path(__file__).parent / "fixtures" / "adversarial"
ROBOTS = Path(__file__).parents[1] / "robots"


def load(name: str, **kwargs) -> Chain:
    return Chain.from_urdf(CORPUS / name, **kwargs)


def pose(xyz, rpy=(0.0, 0.0, 0.0)) -> np.ndarray:
    """URDF origin: translation xyz, fixed-axis roll, pitch, yaw (scipy, independent of robokin)."""
    t = np.eye(4)
    t[:3, :3] = Rotation.from_euler("xyz", rpy).as_matrix()
    t[:3, 3] = xyz
    return t


def turn(axis, angle) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3] = Rotation.from_rotvec(np.asarray(axis, dtype=float) * angle).as_matrix()
    return t


SHOULDER, ELBOW = pose((0, 0, 0.3)), pose((0.4, 0, 0))


def arm_fk(q, shoulder=SHOULDER, elbow=ELBOW) -> np.ndarray:
    """The fixtures' two-joint arm: shoulder about z, elbow about y (composed with scipy)."""
    return shoulder @ turn((0, 0, 1), q[0]) @ elbow @ turn((0, 1, 0), q[1])


# ----------------------------------------------------------------------------- refused fixtures

REFUSED = [
    # (fixture, error type, regular expression the message must match, element named or None)
    (
        "malformed_unclosed_tag.urdf",
        URDFError,
        r"malformed XML: Opening and ending tag mismatch.*line 9",
        None,
    ),
    ("malformed_content_after_root.urdf", URDFError, r"malformed XML: Extra content.*line 10", None),
    ("malformed_not_xml.urdf", URDFError, r"malformed XML: Start tag expected", None),
    ("empty_file.urdf", URDFError, r"malformed XML: Document is empty", None),
    ("root_not_robot.urdf", URDFError, r"root element is <sdf>, not <robot>", None),
    ("joint_without_name.urdf", URDFError, r"a <joint> \(line 8\): has no name attribute", None),
    (
        "joint_without_type.urdf",
        URDFError,
        r"joint 'elbow' \(line 8\): has no type attribute; URDF joint types",
        "elbow",
    ),
    ("link_without_name.urdf", URDFError, r"a <link> \(line 6\): has no name attribute", None),
    ("joint_without_parent.urdf", URDFError, r"joint 'elbow' \(line 8\): has no <parent link=", "elbow"),
    ("joint_without_child_link.urdf", URDFError, r"joint 'elbow' \(line 8\): has no <child link=", "elbow"),
    ("joint_with_two_origins.urdf", URDFError, r"joint 'elbow' \(line 8\): has 2 <origin> elements", "elbow"),
    ("joint_with_two_parents.urdf", URDFError, r"joint 'elbow' \(line 8\): has 2 <parent> elements", "elbow"),
    ("origin_xyz_two_numbers.urdf", URDFError, r"<origin xyz='0.4 0' has 2 numbers, expected 3", "elbow"),
    ("origin_rpy_four_numbers.urdf", URDFError, r"<origin rpy='0 0 0 1' has 4 numbers, expected 3", "elbow"),
    ("axis_two_numbers.urdf", URDFError, r"<axis xyz='0 1' has 2 numbers, expected 3", "elbow"),
    ("xyz_not_numeric.urdf", URDFError, r"<origin xyz='0.4 zero 0' is not a list of numbers", "elbow"),
    ("xyz_python_only_number.urdf", URDFError, r"<origin xyz='1_000 0 0' is not a list of numbers", "elbow"),
    ("limit_not_numeric.urdf", URDFError, r"<limit lower='-pi' is not a list of numbers", "elbow"),
    ("mimic_multiplier_not_numeric.urdf", URDFError, r"<mimic multiplier='-1x' is not a list", "elbow"),
    (
        "unknown_joint_type.urdf",
        URDFError,
        r"joint 'elbow' .*type 'ball'; URDF joint types are continuous",
        "elbow",
    ),
    (
        "unsupported_floating_joint.urdf",
        UnsupportedJointError,
        r"joint 'elbow' on the path .* is floating",
        "elbow",
    ),
    (
        "mimic_missing_joint.urdf",
        URDFError,
        r"'finger_joint' mimics joint 'elbw', which does not exist \(did you mean 'elbow'\?\)",
        "finger_joint",
    ),
    (
        "mimic_cycle.urdf",
        URDFError,
        r"mimic joints form a cycle: 'shoulder' → 'wrist' → 'elbow' → 'shoulder'",
        "shoulder",
    ),
    ("mimic_of_itself.urdf", URDFError, r"mimic joints form a cycle: 'elbow' → 'elbow'", "elbow"),
    (
        "mimic_overflow.urdf",
        URDFError,
        r"mimic chain 'wrist' → 'elbow' → 'shoulder' composes to a non-finite",
        "wrist",
    ),
    (
        "duplicate_link_names.urdf",
        URDFError,
        r"link names must be unique; defined more than once: 'upper_arm'",
        "upper_arm",
    ),
    (
        "duplicate_joint_names.urdf",
        URDFError,
        r"joint names must be unique; defined more than once: 'shoulder'",
        "shoulder",
    ),
    ("several_roots.urdf", URDFError, r"2 root links \('base_link', 'camera'\).*pass base=", None),
    (
        "loop_with_root.urdf",
        URDFError,
        r"'forearm' is the child of two joints, 'elbow' and 'strut'.*tree",
        "strut",
    ),
    ("loop_without_root.urdf", URDFError, r"'bc', 'ca', 'ab' form a closed loop 'b' → 'c' → 'a' → 'b'", "bc"),
    ("joint_to_itself.urdf", URDFError, r"joint 'elbow' connects link 'forearm' to itself", "elbow"),
    ("zero_axis.urdf", URDFError, r"joint 'elbow' \(revolute\) has the zero axis", "elbow"),
    ("huge_offset.urdf", URDFError, r"joint 'elbow' has an <origin> offset of 1e\+300 m.*units", "elbow"),
    ("nan_limit.urdf", URDFError, r"joint 'elbow' has a NaN position limit", "elbow"),
    ("empty_limit_range.urdf", URDFError, r"joint 'elbow' has the empty range \[inf, inf\]", "elbow"),
    ("lower_above_upper.urdf", URDFError, r"joint 'elbow' has lower limit 1.5 > upper limit -1.5", "elbow"),
    ("empty_robot.urdf", URDFError, r"the URDF defines no links", None),
    (
        "single_link.urdf",
        URDFError,
        r"no link lies below base 'base_link', so there is no chain",
        "base_link",
    ),
    ("no_moving_joints.urdf", URDFError, r"path 'base_link' → 'forearm' has no moving joint", "forearm"),
    ("xacro_macro.urdf.xacro", XacroError, r"xacro file, not plain URDF.*expand it first", None),
    (
        "xacro_other_prefix.urdf",
        XacroError,
        r"xacro file, not plain URDF \(line 4 uses the xacro namespace\)",
        None,
    ),
    ("billion_laughs.urdf", URDFError, r"DOCTYPE declarations are not accepted.*never expands", None),
    ("external_entity.urdf", URDFError, r"DOCTYPE declarations are not accepted.*never expands", None),
    ("external_dtd.urdf", URDFError, r"DOCTYPE declarations are not accepted", None),
    ("parameter_entity.urdf", URDFError, r"DOCTYPE declarations are not accepted", None),
]


@pytest.mark.parametrize(("fixture", "error", "words", "element"), REFUSED, ids=[r[0] for r in REFUSED])
def test_refused_fixture_names_the_problem(fixture, error, words, element):
    with pytest.raises(error, match=words) as info:
        load(fixture)
    assert type(info.value) is error  # not a broader or unrelated subclass
    assert str(CORPUS / fixture) in str(info.value)  # the message names the file
    assert info.value.element == element


def test_every_fixture_is_exercised():
    covered = {r[0] for r in REFUSED} | LOADED
    assert covered == {p.name for p in CORPUS.iterdir()}


# ----------------------------------------------------------------------------- odd but valid fixtures

LOADED = {
    "origin_without_xyz.urdf",
    "numbers_in_odd_forms.urdf",
    "huge_axis.urdf",
    "infinite_limits.urdf",
    "several_roots.urdf",
    "odd_names.urdf",
    "comments_and_cdata.urdf",
    "unknown_elements.urdf",
    "expanded_xacro.urdf",
    "unresolvable_meshes.urdf",
}
Q = np.array([0.7, -1.1])


@pytest.mark.parametrize(
    "fixture",
    ["numbers_in_odd_forms.urdf", "comments_and_cdata.urdf", "unknown_elements.urdf", "expanded_xacro.urdf"],
)
def test_odd_but_valid_files_load_the_plain_arm(fixture):
    chain = load(fixture)
    assert chain.joint_names == ("shoulder", "elbow")
    np.testing.assert_allclose(chain.fk(Q), arm_fk(Q), atol=1e-14)
    np.testing.assert_array_equal(chain.lower, [-2, -2])
    assert chain.warnings == ()


def test_origin_without_xyz_defaults_to_zero():
    chain = load("origin_without_xyz.urdf")
    expected = arm_fk(Q, shoulder=pose((0, 0, 0), (0, 0, math.pi / 2)), elbow=np.eye(4))
    np.testing.assert_allclose(chain.fk(Q), expected, atol=1e-14)


def test_huge_axis_keeps_its_direction():
    """‖(0, 1e300, 0)‖² overflows; the axis must still be y, not the zero vector."""
    chain = load("huge_axis.urdf")
    np.testing.assert_allclose(chain.screws_space[1, :3], [0, 1, 0], atol=0)
    np.testing.assert_allclose(chain.fk(Q), arm_fk(Q), atol=1e-14)


def test_infinite_limits_mean_unlimited():
    chain = load("infinite_limits.urdf")
    np.testing.assert_array_equal(chain.lower, [-2, -np.inf])
    np.testing.assert_array_equal(chain.upper, [2, np.inf])


def test_several_roots_load_once_a_base_is_chosen():
    chain = load("several_roots.urdf", base="base_link")
    assert chain.tip_link == "forearm"
    assert "camera" not in chain.link_names
    np.testing.assert_allclose(chain.fk(Q), arm_fk(Q), atol=1e-14)


def test_odd_names_survive_escaping_and_unicode():
    chain = load("odd_names.urdf")
    assert chain.joint_names == ("schulter <1>", "ellbogen")
    assert chain.base_link == "base & stand"
    assert chain.tip_link == "前腕"
    np.testing.assert_allclose(chain.fk(Q, link="前腕"), arm_fk(Q), atol=1e-14)


def test_unresolvable_meshes_are_warnings_only():
    with pytest.warns(robokin.MeshWarning, match="4 mesh findings"):
        chain = load("unresolvable_meshes.urdf")
    np.testing.assert_allclose(chain.fk(Q), arm_fk(Q), atol=1e-14)
    assert [v.mesh for v in chain.visuals] == [None] * 4
    text = "\n".join(chain.warnings)
    assert len(chain.warnings) == 4
    for words in ("no_such_package", "missing.dae", "not supported", "/no/such/dir/forearm.obj"):
        assert words in text


# ----------------------------------------------------------------------------- entities and DTDs


@pytest.mark.parametrize("encoding", ["utf-8", "utf-16", "utf-16-le", "utf-32"])
@pytest.mark.parametrize("fixture", ["billion_laughs.urdf", "external_entity.urdf", "parameter_entity.urdf"])
def test_entities_are_never_expanded_in_any_encoding(tmp_path, fixture, encoding):
    """The DTD check sees the decoded text, so a UTF-16 file cannot slip a DOCTYPE past it."""
    text = (CORPUS / fixture).read_text(encoding="utf-8")
    if encoding != "utf-8":
        text = text.replace('<?xml version="1.0"?>', f'<?xml version="1.0" encoding="{encoding.upper()}"?>')
    path = tmp_path / fixture
    path.write_bytes(text.encode(encoding))
    tracemalloc.start()
    start = time.perf_counter()
    try:
        with pytest.raises(URDFError, match="DOCTYPE declarations are not accepted") as info:
            Chain.from_urdf(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert time.perf_counter() - start < 2.0
    assert peak < 20e6  # expanding the laughs would take gigabytes
    assert "root:" not in str(info.value)  # nothing of /etc/passwd


# ----------------------------------------------------------------------------- sources and encodings

ARM = (CORPUS / "odd_names.urdf").read_text(encoding="utf-8")


def declare(text: str, encoding: str) -> str:
    return text.replace('<?xml version="1.0"?>', f'<?xml version="1.0" encoding="{encoding}"?>')


@pytest.mark.parametrize(
    ("label", "data"),
    [
        ("utf-8 with BOM", b"\xef\xbb\xbf" + ARM.encode("utf-8")),
        ("utf-16 with BOM", declare(ARM, "UTF-16").encode("utf-16")),
        ("utf-16-be without BOM", declare(ARM, "UTF-16BE").encode("utf-16-be")),
        ("utf-32 with BOM", declare(ARM, "UTF-32").encode("utf-32")),
        ("declared gb18030", declare(ARM, "GB18030").encode("gb18030")),
    ],
)
def test_files_in_other_encodings_keep_their_names(tmp_path, label, data):
    path = tmp_path / "arm.urdf"
    path.write_bytes(data)
    for source in (path, data):
        chain = Chain.from_urdf(source)
        assert chain.tip_link == "前腕", label
        np.testing.assert_allclose(chain.fk(Q), arm_fk(Q), atol=1e-14)


def test_declared_latin1_file_and_the_same_text_as_a_string():
    latin = declare(ARM.replace("前腕", "Unterarm"), "ISO-8859-1")
    assert Chain.from_urdf(latin.encode("latin-1")).link_names.count("Oberarm_ä") == 1
    # A str is already decoded: its declaration must not make robokin decode it a second time.
    assert "Oberarm_ä" in Chain.from_urdf(latin).link_names


def test_undeclared_latin1_bytes_are_refused_with_advice(tmp_path):
    path = tmp_path / "latin.urdf"
    path.write_bytes(ARM.replace("前腕", "Unterarm").encode("latin-1"))
    with pytest.raises(URDFError, match=r"not valid utf-8 text \(byte \d+, line 5.*encoding=\"ISO-8859-1\""):
        Chain.from_urdf(path)


@pytest.mark.parametrize("encoding", ["klingon", "base64", "rot13"])
def test_declared_encoding_that_is_not_a_text_encoding(encoding):
    with pytest.raises(URDFError, match=f"unknown text encoding '{encoding}'"):
        Chain.from_urdf(declare(ARM, encoding).encode())


def test_bytes_and_buffers_load_like_the_file():
    expected = load("odd_names.urdf").fk(Q)
    data = (CORPUS / "odd_names.urdf").read_bytes()
    for source in (data, bytearray(data), memoryview(data)):
        np.testing.assert_allclose(Chain.from_urdf(source).fk(Q), expected, atol=0)  # type: ignore[arg-type]
    with pytest.raises(URDFError, match=r"contain no XML.*pass its path as str or pathlib.Path"):
        Chain.from_urdf(str(CORPUS / "odd_names.urdf").encode())  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("source", "error", "words"),
    [
        ("", robokin.InputError, "empty or blank string"),
        ("  \n", robokin.InputError, "empty or blank string"),
        (str(CORPUS) + "/", URDFError, "is a folder, not a URDF file"),
        ("robot.urdf\x00", URDFError, "cannot read the URDF file"),
        ("no such robot", URDFError, r"not found \(a string is read as XML only if it starts with '<'\)"),
        ('<robot name="\ud800"/>', URDFError, "lone surrogate"),
        (3.5, robokin.InputError, "got float"),
    ],
)
def test_unusable_sources(source, error, words):
    with pytest.raises(error, match=words):
        Chain.from_urdf(source)


# ----------------------------------------------------------------------------- size and depth


@pytest.mark.parametrize("depth", [300, 10_000])
@pytest.mark.parametrize("inside", ["visual", "robot"])
def test_deep_nesting_is_refused_quickly(depth, inside):
    nest = "<a>" * depth + "</a>" * depth
    if inside == "visual":
        text = ARM.replace(
            '<link name="前腕"/>', f'<link name="前腕"><visual><geometry>{nest}</geometry></visual></link>'
        )
    else:
        text = ARM.replace("</robot>", nest + "</robot>")
    start = time.perf_counter()
    with pytest.raises(URDFError, match="nest more than 256 levels deep"):
        Chain.from_urdf(text)
    assert time.perf_counter() - start < 1.0


def long_arm(n: int, every: int) -> str:
    """A serial chain of n links: a revolute joint every ``every`` links, fixed joints between."""
    parts = ['<robot name="long"><link name="l0"/>']
    for i in range(1, n + 1):
        kind = "revolute" if i % every == 0 else "fixed"
        limit = '<limit lower="-1" upper="1" effort="1" velocity="1"/>' if kind != "fixed" else ""
        parts.append(
            f'<link name="l{i}"/><joint name="j{i}" type="{kind}"><parent link="l{i - 1}"/>'
            f'<child link="l{i}"/><origin xyz="0 0 0.001" rpy="0 0 0.01"/><axis xyz="0 1 0"/>{limit}</joint>'
        )
    parts.append("</robot>")
    return "".join(parts)


def timed_load(text: str) -> tuple[Chain, float]:
    best, chain = math.inf, None
    for _ in range(2):
        start = time.perf_counter()
        chain = Chain.from_urdf(text)
        best = min(best, time.perf_counter() - start)
    assert chain is not None
    return chain, best


def test_long_serial_file_loads_in_linear_time():
    """20 000 links in one path (no recursion, no quadratic walk): 4x the links, at most ~6x the time."""
    small, t_small = timed_load(long_arm(5_000, 100))
    big, t_big = timed_load(long_arm(20_000, 100))
    assert (small.dof, big.dof) == (50, 200)
    assert len(big.link_names) == 20_001
    assert t_big < 6.0 * t_small + 0.5
    assert t_big < 20.0
    # The last link: 20 000 steps of translation (0, 0, 1 mm) and yaw 0.01 at q = 0.
    expected = np.eye(4)
    step = pose((0, 0, 0.001), (0, 0, 0.01))
    for _ in range(20_000):
        expected = expected @ step
    np.testing.assert_allclose(big.fk(np.zeros(big.dof)), expected, atol=1e-9)


def test_file_with_too_many_moving_joints_is_refused_quickly():
    start = time.perf_counter()
    with pytest.raises(URDFError, match="more than 1000 moving joints"):
        Chain.from_urdf(long_arm(20_000, 1))
    assert time.perf_counter() - start < 20.0


# ----------------------------------------------------------------------------- fuzzing

BUNDLED = sorted(ROBOTS.glob("*.urdf"))
JUNK = [
    "",
    " ",
    "x",
    "nan",
    "inf",
    "-inf",
    "1e400",
    "-1e-400",
    "0 0",
    "1 2 3 4",
    "1,2,3",
    "0x10",
    "１",
    "1_0",
    "${x}",
    "$(find p)",
    "&amp;",
    "<",
    "revolute",
    "fixed",
    "planar",
    "floating",
    "continuous",
    "prismatic",
    "base_link",
    "tool0",
    "0 0 0",
    "1e300 1e300 1e300",
    "-0",
    "1e-320 0 0",
    "\t\n",
]
NUMBER = re.compile(r"-?\d+(\.\d+)?([eE][-+]?\d+)?")


@st.composite
def small_urdf(draw: st.DrawFn) -> str:
    """A small random tree (the parent of link i is one of the links before it)."""
    n = draw(st.integers(1, 5))
    kinds = st.sampled_from(["revolute", "continuous", "prismatic", "fixed"])
    num = st.floats(-2, 2, allow_nan=False).map(lambda x: f"{x:.3g}")
    parts = ['<robot name="r">', '<link name="l0"/>']
    for i in range(1, n + 1):
        parent = draw(st.integers(0, i - 1))
        kind = draw(kinds)
        xyz, rpy, axis = (" ".join(draw(num) for _ in range(3)) for _ in range(3))
        lower = draw(st.floats(-3, 0, allow_nan=False))
        parts.append(
            f'<link name="l{i}"><visual><geometry><box size="0.1 0.1 0.1"/></geometry></visual></link>'
        )
        mimic = f'<mimic joint="j{draw(st.integers(1, n))}"/>' if draw(st.booleans()) and i > 1 else ""
        parts.append(
            f'<joint name="j{i}" type="{kind}"><parent link="l{parent}"/><child link="l{i}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>'
            f'<limit lower="{lower:.3g}" upper="{lower + 2:.3g}" effort="1" velocity="1"/>{mimic}</joint>'
        )
    parts.append("</robot>")
    return "".join(parts)


def mutate_tree(text: str, data: st.DataObject) -> str:
    """Delete, duplicate, move or re-tag an element, or delete or replace an attribute."""
    root = etree.fromstring(text.encode())
    elements = [e for e in root.iter() if isinstance(e.tag, str)]
    target = data.draw(st.sampled_from(elements))
    action = data.draw(
        st.sampled_from(
            ["delete", "duplicate", "swap", "retag", "drop_attribute", "junk_attribute", "copy_attribute"]
        )
    )
    parent = target.getparent()
    if action == "delete" and parent is not None:
        parent.remove(target)
    elif action == "duplicate" and parent is not None:
        parent.insert(data.draw(st.integers(0, len(parent))), etree.fromstring(etree.tostring(target)))
    elif action == "swap" and parent is not None:
        other = data.draw(st.sampled_from(elements))
        related = target in other.iterancestors() or other in target.iterancestors()
        if other is not target and other.getparent() is not None and not related:
            parent.replace(target, etree.fromstring(etree.tostring(other)))
    elif action == "retag":
        target.tag = data.draw(
            st.sampled_from(["link", "joint", "origin", "axis", "limit", "mimic", "visual", "foo"])
        )
    elif target.attrib:
        key = data.draw(st.sampled_from(sorted(target.attrib)))
        if action == "drop_attribute":
            del target.attrib[key]
        elif action == "junk_attribute":
            target.set(key, data.draw(st.sampled_from(JUNK)))
        else:
            source = data.draw(st.sampled_from(elements))
            values = sorted(source.attrib.values())
            if values:
                target.set(key, data.draw(st.sampled_from(values)))
    return etree.tostring(root, encoding="unicode")


def mutate_text(text: str, data: st.DataObject) -> str:
    """Replace a number with junk, truncate, or splice in a few random characters."""
    action = data.draw(st.sampled_from(["number", "truncate", "splice"]))
    if action == "number":
        numbers = list(NUMBER.finditer(text))
        if numbers:
            m = data.draw(st.sampled_from(numbers))
            return text[: m.start()] + data.draw(st.sampled_from(JUNK)) + text[m.end() :]
        return text
    at = data.draw(st.integers(0, len(text)))
    if action == "truncate":
        return text[:at]
    return text[:at] + data.draw(st.text(alphabet='<>/="& xyz0123456789.-eE\n', max_size=8)) + text[at:]


@st.composite
def mutated_urdf(draw: st.DrawFn) -> str:
    data = draw(st.data())
    if draw(st.booleans()):
        text = draw(st.sampled_from(BUNDLED)).read_text(encoding="utf-8")
    else:
        text = draw(small_urdf())
    for _ in range(draw(st.integers(1, 3))):
        try:
            text = mutate_tree(text, data) if draw(st.booleans()) else mutate_text(text, data)
        except etree.XMLSyntaxError:  # an earlier text mutation broke the XML: keep mutating text
            text = mutate_text(text, data)
    return text


def check_loaded(chain: Chain, seed: int) -> None:
    rng = np.random.default_rng(seed)
    lo = np.clip(chain.lower, -math.pi, math.pi)
    hi = np.clip(chain.upper, -math.pi, math.pi)
    for q in (np.clip(np.zeros(chain.dof), lo, hi), rng.uniform(lo, hi)):
        assert np.isfinite(chain.fk(q)).all()
        assert np.isfinite(chain.jacobian(q)).all()
        for link in chain.link_names[:20]:
            assert np.isfinite(chain.fk(q, link=link)).all()


@settings(suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much], deadline=None)
@given(mutated_urdf(), st.integers(0, 2**32 - 1), st.data())
def test_fuzzed_urdfs_raise_only_robokin_errors(text, seed, data):
    links = re.findall(r'<link name="([^"]*)"', text)
    kwargs = {}
    if links and data.draw(st.booleans()):  # sometimes a base or tip, which may be far from the root
        kwargs[data.draw(st.sampled_from(["base", "tip"]))] = data.draw(st.sampled_from(links))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("error")  # a numpy overflow warning is a bug too
        warnings.simplefilter("always", robokin.URDFWarning)  # findings: recorded, checked below
        try:
            chain = Chain.from_urdf(text, **kwargs)
        except RobokinError:
            return
        check_loaded(chain, seed)
    assert all(issubclass(w.category, robokin.URDFWarning) for w in caught)
    assert bool(caught) == bool(chain.warnings)


# ----------------------------------------------------------------------------- undeclared prefixes


@pytest.mark.parametrize(
    ("body", "words"),
    [
        ('<link name="a"><drake:x></link>', "Opening and ending tag mismatch"),
        ('<link name="a"><drake:x/>&undefined;</link>', "Entity 'undefined' not defined"),
        ('<link name="a"><drake:x/></link></robot><link name="b"/>', "Extra content at the end"),
        ("<drake:x>" * 300 + "</drake:x>" * 300, "nest more than 256 levels deep"),
    ],
)
def test_undeclared_prefixes_do_not_excuse_other_xml_errors(body, words):
    text = f'<robot name="r">{body}<link name="b2"/></robot>'
    with pytest.raises(URDFError, match=words) as info:
        Chain.from_urdf(text)
    assert "Namespace prefix" not in str(info.value)


def test_undeclared_prefixes_do_not_excuse_entity_declarations():
    text = (
        '<?xml version="1.0"?><!DOCTYPE robot [<!ENTITY lol "lol">]>'
        '<robot name="r"><link name="a" drake:x="&lol;"/></robot>'
    )
    with pytest.raises(URDFError, match="DOCTYPE declarations are not accepted"):
        Chain.from_urdf(text)
