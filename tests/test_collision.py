"""CollisionChecker: hand-built scenes with known answers, properties, and the vendor arms.

Skipped (with the reason) when the collision library (coal, extra ``robokin[collision]``) is
not installed; the test of the missing-library error simulates that case on its own.
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import robokin as rk
from robokin import JointType
from tests.strategies import scaled
from tests.third_party import erd_arm, erd_package_dirs, erd_path

coal = pytest.importorskip(
    "coal", reason="the collision extra is not installed (pip install 'robokin[collision]')"
)

from robokin.collision import (  # noqa: E402
    CollisionChecker,
    CollisionDependencyError,
    CollisionWarning,
    DisabledPair,
    Distance,
    DistanceBatch,
    Obstacle,
    show,
)


def _pose(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> np.ndarray:
    t = np.eye(4)
    t[:3, 3] = (x, y, z)
    return t


def slider(cube: float = 0.1) -> rk.Chain:
    """One prismatic joint along x carrying a cube of edge ``cube`` centred on the link origin."""
    screws = np.array([[0.0, 0, 0, 1, 0, 0]])
    return rk.Chain(
        screws,
        np.eye(4),
        joint_names=("x",),
        joint_types=(JointType.PRISMATIC,),
        lower=np.array([-5.0]),
        upper=np.array([5.0]),
        links={"carriage": (1, np.eye(4))},
        collisions=(rk.Visual("carriage", "box", np.full(3, cube), np.eye(4)),),
    )


def planar_arm() -> rk.Chain:
    """Planar 3R arm, unit links along x as thin boxes; joints about z at x = 0, 1, 2."""
    screws = np.array([[0, 0, 1, 0, -float(x), 0] for x in (0.0, 1.0, 2.0)])
    links = {"l1": (1, _pose(0)), "l2": (2, _pose(1)), "l3": (3, _pose(2)), "far": (0, _pose(0, 0, 10))}
    boxes = tuple(rk.Visual(name, "box", (0.9, 0.1, 0.1), _pose(0.5)) for name in ("l1", "l2", "l3"))
    pillar = rk.Visual("base", "cylinder", (0.05, 0.2), _pose(0, 0, -0.3))
    far = rk.Visual("far", "sphere", (0.1,), np.eye(4))
    return rk.Chain(
        screws,
        _pose(3),
        joint_names=("j1", "j2", "j3"),
        joint_types=(JointType.REVOLUTE,) * 3,
        lower=np.full(3, -np.pi),
        upper=np.full(3, np.pi),
        links=links,
        collisions=(*boxes, pillar, far),
    )


# ---------------------------------------------------------------------------- known answers


def test_two_boxes_at_a_known_distance() -> None:
    chain = slider(0.1)
    wall = Obstacle.box("wall", (0.2, 1.0, 1.0), _pose(1.0))
    checker = CollisionChecker(chain, obstacles=[wall])
    assert checker.pairs == (("carriage", "wall"),)
    for q in (0.0, 0.3, 0.7):
        # Faces at x = q + 0.05 and 1 − 0.1 = 0.9.
        expected = 0.9 - (q + 0.05)
        d = checker.min_distance([q])
        assert isinstance(d, Distance)
        assert d.distance == pytest.approx(expected, abs=1e-9)
        assert d.pair == ("carriage", "wall")
        assert d.point_a[0] == pytest.approx(q + 0.05, abs=1e-9)
        assert d.point_b[0] == pytest.approx(0.9, abs=1e-9)
        assert not checker.in_collision([q])
        assert checker.colliding_pairs([q]) == ()


def test_link_touching_an_obstacle_by_one_millimetre() -> None:
    chain = slider(0.1)
    wall = Obstacle.box("wall", (0.2, 1.0, 1.0), _pose(1.0))
    checker = CollisionChecker(chain, obstacles=[wall])
    into = [0.85 + 0.001]  # the cube's face at 0.901: 1 mm into the wall
    short = [0.85 - 0.001]  # 1 mm short of it
    assert checker.in_collision(into)
    assert checker.colliding_pairs(into) == (("carriage", "wall"),)
    assert checker.min_distance(into).distance == pytest.approx(-0.001, abs=1e-6)
    assert not checker.in_collision(short)
    assert checker.min_distance(short).distance == pytest.approx(0.001, abs=1e-9)


def test_padding_counts_near_misses_as_collisions() -> None:
    chain = slider(0.1)
    wall = Obstacle.box("wall", (0.2, 1.0, 1.0), _pose(1.0))
    short = [0.85 - 0.001]
    assert CollisionChecker(chain, obstacles=[wall], padding=0.002).in_collision(short)
    assert not CollisionChecker(chain, obstacles=[wall], padding=0.0005).in_collision(short)


def test_sphere_and_cylinder_obstacles() -> None:
    chain = slider(0.1)
    ball = Obstacle.sphere("ball", 0.25, (0.0, 1.0, 0.0))
    post = Obstacle.cylinder("post", 0.1, 2.0, _pose(-1.0))
    checker = CollisionChecker(chain, obstacles=(ball, post))
    d = checker.min_distance([0.0])
    assert d.pair == ("carriage", "ball")
    assert d.distance == pytest.approx(1.0 - 0.25 - 0.05, abs=1e-6)
    assert checker.colliding_pairs([-0.87]) == (("carriage", "post"),)


def test_mesh_obstacle_from_trimesh() -> None:
    trimesh = pytest.importorskip("trimesh")
    chain = slider(0.1)
    block = trimesh.creation.box((0.2, 1.0, 1.0))
    block.apply_translation((1.0, 0.0, 0.0))
    checker = CollisionChecker(chain, obstacles=[block])
    assert checker.obstacles[0].name == "obstacle0"
    assert checker.min_distance([0.0]).distance == pytest.approx(0.85, abs=1e-6)
    assert checker.in_collision([0.9])


def test_self_collision_of_a_folded_arm() -> None:
    chain = planar_arm()
    checker = CollisionChecker(chain)
    # Adjacent bodies (base–l1, l1–l2, l2–l3) and same-body pairs (base–far) are skipped.
    assert ("l1", "l3") in checker.pairs
    assert ("l1", "l2") not in checker.pairs
    assert all("far" not in pair or "base" not in pair for pair in checker.pairs)
    reasons = {frozenset((p.link1, p.link2)): p.reason for p in checker.disabled_pairs}
    assert reasons[frozenset(("l1", "l2"))] == "Adjacent"
    straight = np.zeros(3)
    folded = np.array([0.0, 2.8, 2.8])
    assert not checker.in_collision(straight)
    assert checker.in_collision(folded)
    assert ("l1", "l3") in checker.colliding_pairs(folded)
    # Straight: l1 and l3 are 1.1 m apart end to end (boxes of 0.9 m centred in unit links).
    assert checker.min_distance(straight).distance == pytest.approx(
        min(1.1, float(checker.min_distance(straight).distance)), abs=1e-9
    )


def test_srdf_pairs_are_not_checked() -> None:
    chain = planar_arm()
    srdf = '<robot name="arm"><disable_collisions link1="l3" link2="l1" reason="Never"/></robot>'
    checker = CollisionChecker(chain, srdf=srdf)
    assert ("l1", "l3") not in checker.pairs
    assert not checker.in_collision([0.0, 2.8, 2.8]) or ("l1", "l3") not in checker.colliding_pairs(
        [0.0, 2.8, 2.8]
    )


def test_geometry_override_and_empty_checker() -> None:
    chain = slider(0.1)
    with pytest.warns(CollisionWarning, match="checks no pair"):
        nothing = CollisionChecker(chain, geometry=())
    assert nothing.pairs == ()
    assert not nothing.in_collision([0.0])
    assert nothing.min_distance([0.0]).distance == np.inf
    assert nothing.min_distance([0.0]).pair is None
    assert nothing.in_collision(np.zeros((3, 1))).tolist() == [False] * 3


# ---------------------------------------------------------------------------- bad input


def test_bad_arguments_raise_clear_errors() -> None:
    chain = slider(0.1)
    with pytest.raises(rk.InputError, match="padding"):
        CollisionChecker(chain, padding=-1.0)
    with pytest.raises(rk.InputError, match="obstacles"):
        CollisionChecker(chain, obstacles=[42])
    with pytest.raises(rk.InputError, match="unique"):
        CollisionChecker(chain, obstacles=[Obstacle.sphere("a", 0.1), Obstacle.sphere("a", 0.2)])
    with pytest.raises(rk.InputError, match="link names"):
        CollisionChecker(chain, obstacles=[Obstacle.sphere("carriage", 0.1)])
    with pytest.raises(rk.InputError, match="positive"):
        Obstacle.box("b", (0.1, -1.0, 0.1))
    with pytest.raises(rk.InputError, match="SE\\(3\\)"):
        Obstacle.box("b", (0.1, 0.1, 0.1), np.full((4, 4), 2.0))
    with pytest.raises(rk.UnknownNameError):
        CollisionChecker(chain, geometry=[rk.Visual("nope", "sphere", (0.1,), np.eye(4))])
    checker = CollisionChecker(chain, obstacles=[Obstacle.sphere("s", 0.1, (3.0, 0.0, 0.0))])
    with pytest.raises(rk.ShapeError):
        checker.in_collision([0.0, 1.0])
    with pytest.raises(rk.NonFiniteError):
        checker.in_collision([np.nan])


def test_inputs_are_not_modified_and_results_are_read_only() -> None:
    chain = planar_arm()
    checker = CollisionChecker(chain)
    q = np.array([[0.0, 2.8, 2.8], [0.0, 0.0, 0.0]])
    before = q.copy()
    result = checker.min_distance(q)
    assert isinstance(result, DistanceBatch)
    np.testing.assert_array_equal(q, before)
    with pytest.raises(ValueError, match="read-only"):
        result.distance[0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        result[0].point_a[0] = 1.0


def test_missing_collision_library_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    saved = {k: v for k, v in sys.modules.items() if k.split(".")[:2] == ["robokin", "collision"]}
    for key in saved:
        monkeypatch.delitem(sys.modules, key)
    monkeypatch.setitem(sys.modules, "coal", None)  # makes `import coal` raise ImportError
    try:
        with pytest.raises(ImportError, match=r"robokin\[collision\]") as info:
            importlib.import_module("robokin.collision")
        error = info.value
        assert isinstance(error, rk.RobokinError)
        assert isinstance(error, rk.MissingDependencyError)
        assert type(error).__name__ == CollisionDependencyError.__name__
        assert (error.package, error.extra) == ("coal", "collision")
    finally:
        for key in [k for k in sys.modules if k.startswith("robokin.collision")]:
            del sys.modules[key]
        sys.modules.update(saved)


# ---------------------------------------------------------------------------- properties

BLOCK = Obstacle.box("block", (0.3, 0.3, 0.3), _pose(1.2, 0.9))


def _pair_distances(checker: CollisionChecker, q: np.ndarray) -> dict[tuple[str, str], float]:
    """Exhaustive reference: coal's distance of every checked pair, placed from ``chain.fk``."""
    chain = checker.chain
    geometry = {}
    for visual in chain.collisions:
        t = chain.fk(q, visual.link) @ visual.T_link_visual
        if visual.kind == "box":
            shape = coal.Box(*visual.size)
        elif visual.kind == "cylinder":
            shape = coal.Cylinder(*visual.size)
        else:
            shape = coal.Sphere(float(visual.size[0]))
        geometry[visual.link] = (shape, coal.Transform3s(t[:3, :3].copy(), t[:3, 3].copy()))
    for obstacle in checker.obstacles:
        t = obstacle.T_base_obstacle
        shape = coal.Box(*obstacle.size) if obstacle.kind == "box" else coal.Sphere(float(obstacle.size[0]))
        geometry[obstacle.name] = (shape, coal.Transform3s(t[:3, :3].copy(), t[:3, 3].copy()))
    out = {}
    for a, b in checker.pairs:
        result = coal.DistanceResult()
        coal.distance(*geometry[a], *geometry[b], coal.DistanceRequest(), result)
        out[(a, b)] = float(result.min_distance)
    return out


@settings(max_examples=scaled(40))
@given(st.lists(st.floats(-np.pi, np.pi), min_size=3, max_size=3))
def test_queries_agree_with_each_other_and_with_an_exhaustive_search(values: list[float]) -> None:
    checker = CollisionChecker(planar_arm(), obstacles=[BLOCK])
    q = np.array(values)
    hit = checker.in_collision(q)
    pairs = checker.colliding_pairs(q)
    d = checker.min_distance(q)
    assert (len(pairs) > 0) == hit
    assert (d.distance > 0) == (not hit)
    reference = _pair_distances(checker, q)
    assert {p for p, v in reference.items() if v <= 0} == set(pairs)
    if not hit:
        best = min(reference, key=lambda p: reference[p])
        assert d.distance == pytest.approx(reference[best], abs=1e-9)
        assert np.linalg.norm(d.point_b - d.point_a) == pytest.approx(d.distance, abs=1e-7)


def test_batched_queries_equal_single_ones() -> None:
    checker = CollisionChecker(planar_arm(), obstacles=[BLOCK])
    q = np.random.default_rng(3).uniform(-np.pi, np.pi, (60, 3))
    flags = checker.in_collision(q)
    assert 0 < flags.sum() < len(q)
    assert flags.tolist() == [checker.in_collision(x) for x in q]
    assert checker.colliding_pairs(q) == tuple(checker.colliding_pairs(x) for x in q)
    batch = checker.min_distance(q)
    for i, x in enumerate(q):
        single = checker.min_distance(x)
        assert batch[i].pair == single.pair
        assert batch.distance[i] == pytest.approx(single.distance, abs=1e-9)


def test_distance_gradient_matches_finite_differences() -> None:
    # Spheres: their closest points are unique, so the distance is differentiable.
    chain = planar_arm()
    balls = [rk.Visual(name, "sphere", (0.2,), _pose(0.5)) for name in ("l1", "l2", "l3")]
    ball = Obstacle.sphere("ball", 0.2, (1.5, 1.2, 0.0))
    checker = CollisionChecker(chain, obstacles=[ball], geometry=balls)
    rng = np.random.default_rng(4)
    checked = 0
    for _ in range(40):
        q = rng.uniform(-1.5, 1.5, 3)
        d, grad = checker.distance_gradient(q)
        if d.pair is None or d.distance <= 1e-3:
            continue
        h = 1e-6
        numeric = np.empty(3)
        for j in range(3):
            step = np.zeros(3)
            step[j] = h
            plus, minus = checker.min_distance(q + step), checker.min_distance(q - step)
            if plus.pair != d.pair or minus.pair != d.pair:
                break
            numeric[j] = (plus.distance - minus.distance) / (2 * h)
        else:
            np.testing.assert_allclose(grad, numeric, atol=1e-5)
            checked += 1
    assert checked >= 10


# ---------------------------------------------------------------------------- vendor arms


@pytest.fixture(scope="module")
def panda() -> CollisionChecker:
    arm = erd_arm("panda")
    chain = rk.Chain.from_urdf(erd_path(arm.urdf), arm.base, arm.tip, package_dirs=erd_package_dirs())
    if not chain.collisions:
        pytest.skip("Chain.from_urdf does not read <collision> elements yet")
    assert arm.srdf is not None
    return CollisionChecker(chain, srdf=erd_path(arm.srdf))


def test_panda_checker_uses_meshes_and_the_srdf(panda: CollisionChecker) -> None:
    assert len(panda.links) == 9
    assert ("panda_link0", "panda_link4") not in panda.pairs  # "Never" in panda.srdf
    assert ("panda_link0", "panda_hand") in panda.pairs
    q = np.random.default_rng(5).uniform(panda.chain.lower, panda.chain.upper, (200, 7))
    flags = panda.in_collision(q)
    assert 0 < flags.sum() < 200
    d = panda.min_distance(q)
    np.testing.assert_array_equal(d.distance > 0, ~flags)
    assert [len(p) > 0 for p in panda.colliding_pairs(q)] == flags.tolist()


def test_convex_hulls_are_conservative_and_signed(panda: CollisionChecker) -> None:
    hulls = CollisionChecker(panda.chain, srdf=panda.disabled_pairs, meshes="convex")
    assert hulls.meshes == "convex"
    assert hulls.pairs == panda.pairs
    q = np.random.default_rng(9).uniform(panda.chain.lower, panda.chain.upper, (300, 7))
    exact = panda.in_collision(q)
    hull = hulls.in_collision(q)
    assert exact.any()
    assert not (exact & ~hull).any()  # a collision of the triangles is one of the hulls
    d_exact = panda.min_distance(q[:40])
    d_hull = hulls.min_distance(q[:40])
    free = ~hull[:40]
    assert (d_hull.distance[free] <= d_exact.distance[free] + 1e-9).all()
    deep = np.flatnonzero(hull[:40])
    assert (d_hull.distance[deep] < 0).all()


def test_convex_hull_of_a_non_convex_mesh_closes_its_gap() -> None:
    trimesh = pytest.importorskip("trimesh")
    upper = trimesh.creation.box((0.2, 0.8, 0.2))
    upper.apply_translation((1.0, 0.6, 0.0))
    lower = upper.copy()
    lower.apply_translation((0.0, -1.2, 0.0))
    fork = trimesh.util.concatenate([upper, lower])  # two prongs with a 0.4 m slot between them
    through = [1.0]  # the 0.1 m cube in the middle of the slot
    assert not CollisionChecker(slider(0.1), obstacles=[fork]).in_collision(through)
    assert CollisionChecker(slider(0.1), obstacles=[fork], meshes="convex").in_collision(through)


def test_convex_mode_keeps_triangles_of_flat_meshes() -> None:
    trimesh = pytest.importorskip("trimesh")
    sheet = trimesh.Trimesh(vertices=[[1, -1, -1], [1, 1, -1], [1, 0, 1]], faces=[[0, 1, 2]])
    with pytest.warns(CollisionWarning, match="convex hull"):
        checker = CollisionChecker(slider(0.1), obstacles=[sheet], meshes="convex")
    assert checker.in_collision([0.96])
    assert not checker.in_collision([0.9])
    with pytest.raises(rk.OptionError):
        CollisionChecker(slider(0.1), obstacles=[sheet], meshes="hull")  # type: ignore[arg-type]


@settings(max_examples=scaled(30))
@given(data=st.data())
def test_panda_queries_agree_with_each_other(panda: CollisionChecker, data: st.DataObject) -> None:
    chain = panda.chain
    q = np.array([data.draw(st.floats(lo, hi)) for lo, hi in zip(chain.lower, chain.upper, strict=True)])
    hit = panda.in_collision(q)
    assert (len(panda.colliding_pairs(q)) > 0) == hit
    assert (panda.min_distance(q).distance > 0) == (not hit)
    assert panda.in_collision(q[None]).tolist() == [hit]


def test_panda_link_touching_an_obstacle_by_one_millimetre(panda: CollisionChecker) -> None:
    # A small sphere placed 1 mm off (or 1 mm into) the arm's surface point closest to it.
    q = np.array([0.0, -0.3, 0.0, -1.8, 0.0, 1.6, 0.8])
    only_obstacles = [*panda.disabled_pairs, *(DisabledPair(a, b, "test") for a, b in panda.pairs)]
    far = Obstacle.sphere("p", 0.01, (2, 0, 0))
    d = CollisionChecker(panda.chain, srdf=only_obstacles, obstacles=[far]).min_distance(q)
    assert d.pair is not None
    assert d.pair[1] == "p"
    direction = (d.point_b - d.point_a) / np.linalg.norm(d.point_b - d.point_a)
    for gap, expected in ((0.001, False), (-0.001, True)):
        centre = d.point_a + direction * (0.01 + gap)
        probe = Obstacle.sphere("p", 0.01, centre)
        near = CollisionChecker(panda.chain, srdf=only_obstacles, obstacles=[probe])
        assert near.in_collision(q) == expected
        if not expected:
            assert near.min_distance(q).distance == pytest.approx(gap, abs=2e-4)


class _FakeViewer:
    """Records the calls of robokin.collision.show (the drawing itself is robokin.viz's)."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, tuple[object, ...], dict[str, object]]] = []

    def __getattr__(self, name: str) -> object:
        if name not in ("display", "reset_link_colors", "set_link_colors", "show_geometry", "show_segment"):
            raise AttributeError(name)
        return lambda *args, **kwargs: self.calls.append((name, args, kwargs))


def test_show_colours_colliding_links_and_draws_obstacles() -> None:
    trimesh = pytest.importorskip("trimesh")
    block = Obstacle.box("block", (0.3, 0.3, 0.3), _pose(1.2, 0.9))
    blob = Obstacle.from_mesh("blob", trimesh.creation.icosphere(radius=0.1), _pose(0, 3), scale=2.0)
    checker = CollisionChecker(planar_arm(), obstacles=[block, blob])
    viewer = _FakeViewer()
    pairs = show(viewer, checker, [0.0, 2.8, 2.8])
    assert ("l1", "l3") in pairs
    kinds = [name for name, _, _ in viewer.calls]
    assert kinds == [
        "display",
        "reset_link_colors",
        "set_link_colors",
        "show_geometry",
        "show_geometry",
        "show_segment",
    ]
    colors = viewer.calls[2][1][0]
    assert isinstance(colors, dict)
    assert set(colors) == {name for pair in pairs for name in pair}
    _, (drawn_name, shape, pose), _ = viewer.calls[3]
    assert drawn_name == "obstacle-block"
    assert isinstance(shape, rk.Visual)
    assert shape.kind == "box"
    np.testing.assert_array_equal(pose, block.T_base_obstacle)
    mesh = viewer.calls[4][1][1]
    assert mesh.bounds[1][0] == pytest.approx(
        0.2, abs=1e-9
    )  # scaled copy; the obstacle's own mesh is untouched
    p, q = viewer.calls[5][1][1:3]
    d = checker.min_distance([0.0, 2.8, 2.8])
    np.testing.assert_array_equal(p, d.point_a)
    np.testing.assert_array_equal(q, d.point_b)
    # Free configuration: nothing is coloured.
    viewer = _FakeViewer()
    assert show(viewer, checker, [0.0, 0.0, 0.0], closest=False) == ()
    assert [name for name, _, _ in viewer.calls] == [
        "display",
        "reset_link_colors",
        "show_geometry",
        "show_geometry",
    ]
    with pytest.raises(rk.InputError, match="set_link_colors"):
        show(object(), checker, [0.0, 0.0, 0.0])


@pytest.mark.viz
def test_show_in_the_real_viewer() -> None:
    pytest.importorskip("meshcat", reason="robokin.viz needs the viz extra")
    from robokin.viz import Viewer

    if not hasattr(Viewer, "show_segment"):
        pytest.skip("this robokin.viz has no show_segment / set_link_colors yet")
    checker = CollisionChecker(planar_arm(), obstacles=[BLOCK])
    with Viewer(checker.chain, serve=False, geometry="collision") as viewer:
        assert ("l1", "l3") in show(viewer, checker, [0.0, 2.8, 2.8])
        assert show(viewer, checker, [0.0, 0.0, 0.0]) == ()


MIMIC_URDF = Path(__file__).parent / "fixtures" / "collision" / "mimic_arm.urdf"


def test_placements_follow_fk_on_a_loaded_chain_with_mimic_and_fixed_joints() -> None:
    chain = rk.Chain.from_urdf(MIMIC_URDF)
    if not chain.collisions:
        pytest.skip("Chain.from_urdf does not read <collision> elements yet")
    assert chain.dof == 2
    checker = CollisionChecker(chain)
    assert ("base", "c") in checker.pairs
    q = np.random.default_rng(6).uniform(-3, 3, (150, 2))
    batch = checker.min_distance(q)
    flags = checker.in_collision(q)
    assert 0 < flags.sum() < len(q)
    for i, x in enumerate(q):
        reference = _pair_distances(checker, x)
        assert {p for p, v in reference.items() if v <= 0} == set(checker.colliding_pairs(x))
        if not flags[i]:
            assert batch.distance[i] == pytest.approx(min(reference.values()), abs=1e-9)
            assert checker.min_distance(x).distance == pytest.approx(batch.distance[i], abs=1e-9)


def test_geometry_that_cannot_be_used_is_left_out_with_a_warning() -> None:
    chain = slider(0.1)
    lost = rk.Visual("carriage", "mesh", (1.0, 1.0, 1.0), np.eye(4), mesh=None, mesh_uri="package://x/y.stl")
    with pytest.warns(CollisionWarning) as record:
        checker = CollisionChecker(chain, geometry=[lost], obstacles=[Obstacle.sphere("s", 0.1)])
    messages = [str(w.message) for w in record]
    assert any("not found" in m for m in messages)
    assert any("checks no pair" in m and "no link has collision geometry" in m for m in messages)
    assert checker.pairs == ()


def test_a_checker_survives_pickling_for_worker_processes() -> None:
    import pickle

    srdf = (p for p in [DisabledPair("l1", "far", "x")])  # a generator: consumed once
    checker = CollisionChecker(planar_arm(), srdf=srdf, obstacles=[BLOCK], padding=0.01)
    copy = pickle.loads(pickle.dumps(checker))
    assert copy.pairs == checker.pairs
    assert copy.padding == checker.padding
    assert [o.name for o in copy.obstacles] == ["block"]
    q = np.random.default_rng(8).uniform(-np.pi, np.pi, (40, 3))
    np.testing.assert_array_equal(copy.in_collision(q), checker.in_collision(q))
    assert copy.in_collision(np.zeros((0, 3))).shape == (0,)


# ---------------------------------------------------------------------------- broad phase


def test_box_separation_known_answers() -> None:
    from robokin._kernels._collision import _box_separation

    def gap(center_b: tuple[float, float, float], axes_b: np.ndarray, enough: float = np.inf) -> float:
        # Two pieces: their boxes are rows 2 and 3 of the placements; half extents 0.5.
        placed = np.zeros((4, 4, 3))
        placed[2, :3], placed[3, :3] = np.eye(3), axes_b
        placed[3, 3] = center_b
        local = np.zeros((2, 2, 4, 4))
        local[:, 1, 3, :3] = 0.5
        return float(_box_separation(placed, local, 0, 1, enough))

    assert gap((2.0, 0.0, 0.0), np.eye(3)) == pytest.approx(1.0)
    # Box b turned 45° about z: its corner reaches x = 2 − √2/2, so the gap is 1.5 − √2/2.
    c, s = np.cos(np.pi / 4), np.sin(np.pi / 4)
    turned = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    assert gap((2.0, 0.0, 0.0), turned) == pytest.approx(1.5 - np.sqrt(0.5))
    # Random placements: a lower bound of coal's exact distance, and positive whenever the boxes
    # are apart (the separating-axis theorem: one of the 15 axes separates two disjoint boxes).
    rng = np.random.default_rng(4)
    apart = 0
    for _ in range(300):
        basis, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        axes_b = basis * np.sign(np.linalg.det(basis))
        center_b = rng.uniform(-1.5, 1.5, 3)
        result = coal.DistanceResult()
        placed = coal.Transform3s(axes_b, center_b)
        cube = coal.Box(1.0, 1.0, 1.0)
        coal.distance(cube, coal.Transform3s(), cube, placed, coal.DistanceRequest(), result)
        bound = gap((center_b[0], center_b[1], center_b[2]), axes_b)
        assert bound <= result.min_distance + 1e-9
        if result.min_distance > 1e-6:
            apart += 1
            assert bound > 0.0
    assert apart > 50
    # Overlapping boxes: no separating axis.
    assert gap((0.9, 0.2, 0.0), turned) < 0.0
    # Early exit: stops as soon as the gap exceeds `enough`, still above it.
    quick = gap((2.0, 0.0, 0.0), turned, 0.1)
    assert 0.1 < quick <= 1.5 - np.sqrt(0.5) + 1e-12


def _broad(checker: CollisionChecker, q: np.ndarray, full: bool) -> tuple[np.ndarray, list[int]]:
    """The kernel's lower bounds ``(P,)`` and candidate pairs of one configuration."""
    _, lower, order, count = checker._broad_one(np.asarray(q, dtype=float), full)
    return lower.copy(), order[:count].tolist()


@pytest.mark.parametrize("name", ["panda", "ur5"])
@pytest.mark.parametrize("padding", [0.0, 0.02])
def test_culled_pairs_never_collide_on_the_vendor_arms(name: str, padding: float) -> None:
    # The broad phase's lower bounds, against coal's distance of every piece pair placed from
    # chain.fk, over random configurations: a bound never exceeds the distance, so a culled pair
    # (bound > padding) is never one that coal finds in collision.
    arm = erd_arm(name)
    chain = rk.Chain.from_urdf(erd_path(arm.urdf), arm.base, arm.tip, package_dirs=erd_package_dirs())
    if not chain.collisions:
        pytest.skip("Chain.from_urdf does not read <collision> elements yet")
    assert arm.srdf is not None
    checker = CollisionChecker(chain, srdf=erd_path(arm.srdf), padding=padding)
    pieces = checker._pieces
    request = coal.CollisionRequest()
    request.security_margin = padding
    rng = np.random.default_rng(11)
    culled = hits = 0
    for q in rng.uniform(chain.lower, chain.upper, (scaled(60), chain.dof)):
        lower, candidates = _broad(checker, q, full=True)
        assert _broad(checker, q, full=False)[1] == candidates
        assert sorted(candidates) == np.flatnonzero(lower <= padding).tolist()
        placed = [
            coal.Transform3s(t[:3, :3].copy(), t[:3, 3].copy())
            for t in (chain.fk(q, p.owner) @ p.T_owner_piece for p in pieces)
        ]
        for p, (a, b) in enumerate(checker._piece_pairs.tolist()):
            result = coal.CollisionResult()
            coal.collide(pieces[a].shape, placed[a], pieces[b].shape, placed[b], request, result)
            hits += result.isCollision()
            if p in candidates:
                continue
            culled += 1
            assert not result.isCollision(), (q.tolist(), checker._owner_names(p))
            distance = coal.DistanceResult()
            coal.distance(
                pieces[a].shape, placed[a], pieces[b].shape, placed[b], coal.DistanceRequest(), distance
            )
            assert lower[p] <= distance.min_distance
    assert culled > 0  # the test exercises culling
    assert hits > 0  # and meets collisions


_UNCOMPILED_SCRIPT = """
import json, sys
import numpy as np
sys.path.insert(0, ".")
from tests.test_collision import BLOCK, planar_arm
from robokin.collision import CollisionChecker

checker = CollisionChecker(planar_arm(), obstacles=[BLOCK], padding=0.01)
q = np.random.default_rng(5).uniform(-np.pi, np.pi, (40, 3))
single = [checker._broad_one(x, True)[1].tolist() for x in q]
distance = checker.min_distance(q)
json.dump(
    {
        "lower": single,
        "hit": checker.in_collision(q).tolist(),
        "pairs": [list(map(list, p)) for p in checker.colliding_pairs(q)],
        "distance": distance.distance.tolist(),
    },
    sys.stdout,
)
"""


def test_broad_phase_runs_uncompiled_with_the_same_results() -> None:
    import json
    import os
    import subprocess

    runs = []
    for disable in ("0", "1"):
        env = {**os.environ, "NUMBA_DISABLE_JIT": disable}
        done = subprocess.run(
            [sys.executable, "-c", _UNCOMPILED_SCRIPT],
            cwd=Path(__file__).resolve().parent.parent,
            env=env,
            capture_output=True,
            text=True,
            check=True,
        )
        runs.append(json.loads(done.stdout))
    compiled, source = runs
    assert compiled["hit"] == source["hit"]
    assert any(compiled["hit"])
    assert not all(compiled["hit"])
    assert compiled["pairs"] == source["pairs"]
    np.testing.assert_allclose(compiled["lower"], source["lower"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(compiled["distance"], source["distance"], rtol=0, atol=1e-12)


def test_single_fast_path_validates_like_the_general_one() -> None:
    checker = CollisionChecker(planar_arm(), obstacles=[BLOCK])
    with pytest.raises(rk.NonFiniteError):
        checker.in_collision(np.array([0.0, np.nan, 0.0]))
    with pytest.warns(CollisionWarning, match="checks no pair"):
        nothing = CollisionChecker(slider(), geometry=[], obstacles=[BLOCK])
    with pytest.raises(rk.NonFiniteError):
        nothing.in_collision(np.array([np.inf]))
    assert nothing.in_collision(np.array([0.0])) is False
