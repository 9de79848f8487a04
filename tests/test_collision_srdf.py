"""SRDF reading and writing, and never_colliding_pairs (MoveIt setup-assistant style)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import robokin as rk
from robokin import JointType
from tests.third_party import erd_arm, erd_package_dirs, erd_path, erd_root

pytest.importorskip("coal", reason="the collision extra is not installed (pip install 'robokin[collision]')")

from robokin.collision import (
    SRDF,
    CollisionChecker,
    DisabledPair,
    SRDFError,
    never_colliding_pairs,
    read_srdf,
    write_srdf,
)
from tests.test_collision import _pose, planar_arm

_PAIR = re.compile(r"<disable_collisions\s+([^>]*?)/?>", re.S)
_ATTR = re.compile(r'(\w+)\s*=\s*"([^"]*)"')


def _srdf_files() -> list[str]:
    root = erd_root()
    if root is None:
        return []
    return sorted(str(p) for p in (root / "robots").glob("*/srdf/*.srdf"))


def _regex_pairs(path: str) -> set[frozenset[str]]:
    """Independent reference: the link pairs found by a regular expression."""
    text = re.sub(r"<!--.*?-->", "", Path(path).read_text(encoding="utf-8"), flags=re.S)
    out = set()
    for match in _PAIR.finditer(text):
        attrs = dict(_ATTR.findall(match.group(1)))
        if attrs.get("link1") and attrs.get("link2") and attrs["link1"] != attrs["link2"]:
            out.add(frozenset((attrs["link1"], attrs["link2"])))
    return out


def test_every_srdf_of_example_robot_data_is_read() -> None:
    files = _srdf_files()
    if not files:
        pytest.skip("example-robot-data is not installed (pip install example-robot-data)")
    assert len(files) >= 20
    total = 0
    for path in files:
        srdf = read_srdf(path)
        assert srdf.source == path
        assert {p.key for p in srdf.disabled} == _regex_pairs(path), path
        total += len(srdf.disabled)
    assert total > 500


def test_panda_srdf_pairs_and_reasons() -> None:
    root = erd_root()
    if root is None:
        pytest.skip("example-robot-data is not installed")
    srdf = read_srdf(root / "robots" / "panda_description" / "srdf" / "panda.srdf")
    assert srdf.robot_name == "panda"
    pairs = {p.key: p.reason for p in srdf.disabled}
    assert pairs[frozenset(("panda_hand", "panda_link3"))] == "Never"
    assert pairs[frozenset(("panda_link0", "panda_link1"))] == "Adjacent"
    assert frozenset(("panda_link0", "panda_link5")) not in pairs


def test_text_source_round_trip_and_pair_order() -> None:
    pairs = (DisabledPair("b", "a", "Never"), DisabledPair("c", "a", "Adjacent"))
    assert pairs[0].link1 == "a"
    assert pairs[0] == DisabledPair("a", "b", "Never")
    text = write_srdf(pairs, robot_name='arm "x"')
    back = read_srdf(text)
    assert back == SRDF('arm "x"', pairs, "<string>")
    assert read_srdf(text.encode()).disabled == pairs


def test_write_srdf_to_a_file(tmp_path: pytest.TempPathFactory) -> None:
    path = tmp_path / "arm.srdf"  # type: ignore[operator]
    text = write_srdf([DisabledPair("l1", "l3", "Never")], path, robot_name="arm")
    assert path.read_text() == text
    assert read_srdf(path).disabled == (DisabledPair("l1", "l3", "Never"),)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("<robot><disable_collisions link1='a'/></robot>", "link1 and link2"),
        ("<robot", "well-formed"),
        ("<model/>", "root element"),
        ('<!DOCTYPE r [<!ENTITY x "y">]><robot/>', "entity"),
    ],
)
def test_bad_srdf_text(text: str, match: str) -> None:
    with pytest.raises(SRDFError, match=match):
        read_srdf(text)


def test_bad_srdf_sources() -> None:
    with pytest.raises(rk.InputError, match="does not exist"):
        read_srdf("/nonexistent/robot.srdf")
    with pytest.raises(rk.InputError, match="path or SRDF text"):
        read_srdf(42)  # type: ignore[arg-type]
    with pytest.raises(rk.InputError, match="different links"):
        DisabledPair("a", "a")
    with pytest.raises(rk.InputError, match="DisabledPair"):
        write_srdf(["a"])  # type: ignore[list-item]
    with pytest.raises(rk.InputError, match="srdf"):
        CollisionChecker(planar_arm(), srdf=[("l1", "l3")])  # type: ignore[list-item]


def test_never_colliding_pairs_of_a_planar_arm() -> None:
    chain = planar_arm()
    found = never_colliding_pairs(chain, samples=400, seed=1)
    by_pair = {p.key: p.reason for p in found}
    assert by_pair[frozenset(("l1", "l2"))] == "Adjacent"
    assert by_pair[frozenset(("base", "far"))] == "Adjacent"  # the same rigid body
    # The sphere 10 m above the base can never touch the arm.
    for link in ("l2", "l3"):
        assert by_pair[frozenset(("far", link))] == "Never"
    # l1 and l3 collide when the arm folds: they must stay checked.
    assert frozenset(("l1", "l3")) not in by_pair
    assert never_colliding_pairs(chain, samples=400, seed=1) == found
    # Pairs reported "Never" do not collide over a fresh sample either.
    checker = CollisionChecker(chain)
    q = np.random.default_rng(99).uniform(-np.pi, np.pi, (300, 3))
    seen = {frozenset(p) for pairs in checker.colliding_pairs(q) for p in pairs}
    assert not seen & {p.key for p in found if p.reason == "Never"}
    # Fed back to a checker, the pairs leave only the ones worth checking.
    assert CollisionChecker(chain, srdf=found).pairs == (("l1", "l3"),)


def test_never_colliding_pairs_reports_pairs_colliding_at_home() -> None:
    chain = planar_arm()
    # A second box on the base lying across l2's home position (x ∈ [1, 2]).
    extra = rk.Visual("base", "box", (0.2, 0.2, 0.2), _pose(1.5))
    geometry = (*chain.collisions, extra)
    found = never_colliding_pairs(chain, samples=200, seed=0, geometry=geometry)
    reasons = {p.key: p.reason for p in found}
    assert reasons[frozenset(("base", "l2"))] == "Default"


def test_never_colliding_pairs_bad_arguments() -> None:
    chain = planar_arm()
    with pytest.raises(rk.InputError, match="samples"):
        never_colliding_pairs(chain, samples=0)
    with pytest.raises(rk.InputError, match="always_fraction"):
        never_colliding_pairs(chain, samples=10, always_fraction=0.0)
    with pytest.raises(rk.InputError, match="seed"):
        never_colliding_pairs(chain, samples=10, seed=-1)


def test_prismatic_chain_without_limits_is_sampled() -> None:
    screws = np.array([[0.0, 0, 0, 1, 0, 0]])
    chain = rk.Chain(
        screws,
        np.eye(4),
        joint_names=("x",),
        joint_types=(JointType.PRISMATIC,),
        lower=np.array([-np.inf]),
        upper=np.array([np.inf]),
        links={"carriage": (1, np.eye(4)), "post": (0, _pose(0.5))},
        collisions=(
            rk.Visual("carriage", "box", (0.1, 0.1, 0.1), np.eye(4)),
            rk.Visual("base", "sphere", (0.05,), _pose(0, 0, -5)),
        ),
    )
    found = never_colliding_pairs(chain, samples=50)
    assert {p.reason for p in found} == {"Adjacent"}


def test_never_colliding_pairs_of_the_panda_match_its_moveit_srdf() -> None:
    arm = erd_arm("panda")
    chain = rk.Chain.from_urdf(erd_path(arm.urdf), arm.base, arm.tip, package_dirs=erd_package_dirs())
    if not chain.collisions:
        pytest.skip("Chain.from_urdf does not read <collision> elements yet")
    assert arm.srdf is not None
    found = never_colliding_pairs(chain, samples=1000, seed=0)
    # The pairs left to check are those MoveIt's setup assistant left in panda.srdf.
    ours = CollisionChecker(chain, srdf=found).pairs
    theirs = CollisionChecker(chain, srdf=erd_path(arm.srdf)).pairs
    assert ours == theirs
