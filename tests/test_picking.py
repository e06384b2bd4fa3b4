"""The picking episodes of notebook 09: planning from graphs, the gripper, and the policies on
hand-built scenes whose outcome is known."""

import json

import numpy as np
import pybullet as pb
import pytest

from thesislib.binpicking.picking import (PickingConfig, PickingScene, choose_target, removal_order, run_episode,
                                          summarise)
from thesislib.binpicking.scenes import SceneConfig, _camera, new_client
from thesislib.graphs import ObstructionGraph

CONFIG = SceneConfig(family="table", image_size=96)


def stack(sizes=((0.05, 0.05, 0.02), (0.03, 0.03, 0.02)), offsets=((0, 0), (0, 0)), extra=()):
    """A builder of boxes stacked on the table: ``sizes`` half extents from the bottom up, each
    centred at ``offsets``; ``extra`` boxes stand beside them on the table."""
    def build():
        client, _ = new_client("table")
        bodies, z = [], 0.0
        for (hx, hy, hz), (dx, dy) in zip(sizes, offsets):
            shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[hx, hy, hz], physicsClientId=client)
            look = pb.createVisualShape(pb.GEOM_BOX, halfExtents=[hx, hy, hz], rgbaColor=[0.2 + 0.3 * len(bodies), 0.5, 0.4, 1],
                                        physicsClientId=client)
            bodies.append(pb.createMultiBody(0.2, shape, look, [dx, dy, z + hz + 0.001], physicsClientId=client))
            z += 2 * hz + 0.001
        for hx, hy, hz, x, y in extra:
            shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[hx, hy, hz], physicsClientId=client)
            bodies.append(pb.createMultiBody(0.2, shape, -1, [x, y, hz + 0.001], physicsClientId=client))
        for _ in range(240):
            pb.stepSimulation(physicsClientId=client)
        camera = _camera(np.random.default_rng(0), "table") | {"eye": [0.35, 0.0, 0.55], "target": [0.0, 0.0, 0.03]}
        return client, bodies, ["box"] * len(bodies), camera
    return build


@pytest.fixture(scope="module")
def two_box_stack():
    scene = PickingScene.make(0, CONFIG, build=stack())
    assert scene.scene.n == 2 and {tuple(e) for e in scene.scene.edges.tolist()} == {(1, 0)}  # the top box obstructs
    return scene


def test_oracle_clears_the_top_box_and_a_direct_lift_fails(two_box_stack):
    oracle = run_episode(two_box_stack, 0, "oracle")
    assert oracle.removed == [1] and oracle.success and oracle.unnecessary == 0 and oracle.failed_picks == 0
    direct = run_episode(two_box_stack, 0, "direct")
    assert direct.removed == [] and not direct.success
    assert direct.max_moved_m > PickingConfig().move_tolerance_m  # the top box rides up with the target
    assert direct.target_rise_m > 0.07  # the lift itself worked: the failure is the disturbance
    top = run_episode(two_box_stack, 1, "direct")  # nothing lies on the top box
    assert top.success and two_box_stack.targets() == [0]


def test_everything_always_succeeds_at_the_worst_cost(two_box_stack):
    beside = PickingScene.make(1, CONFIG, build=stack(extra=((0.02, 0.02, 0.02, -0.15, 0.1), (0.02, 0.02, 0.02, 0.1, -0.15))))
    for scene in (two_box_stack, beside):
        target = 0
        everything = run_episode(scene, target, "everything")
        assert everything.success and len(everything.removed) == scene.scene.n - 1
        for policy in ("oracle", "depth", "random", "direct"):
            other = run_episode(scene, target, policy)
            assert len(other.removed) <= len(everything.removed) and other.unnecessary <= everything.unnecessary
    assert run_episode(beside, 0, "everything").unnecessary == 2  # the two boxes beside the stack


def test_depth_rule_removes_what_lies_above(two_box_stack):
    three = PickingScene.make(2, CONFIG, build=stack(sizes=((0.05, 0.05, 0.02), (0.04, 0.04, 0.015), (0.025, 0.025, 0.015)),
                                                   offsets=((0, 0), (0.005, 0), (0.01, 0))))
    episode = run_episode(three, 0, "depth")
    assert episode.removed == [2, 1] and episode.success  # the top-most first


def test_cycle_rule_on_hand_built_graphs():
    # 0 and 1 obstruct each other and both obstruct 2; 1 shows more pixels, so it goes first
    g = ObstructionGraph(3, [(0, 1), (1, 0), (0, 2), (1, 2)])
    assert removal_order(g, 2, [10, 50, 5]) == [1, 0]
    assert removal_order(g, 2, [50, 10, 5]) == [0, 1]
    # the target on the cycle is never removed; a longer cycle 0 -> 1 -> 3 -> 0 above target 2
    assert removal_order(ObstructionGraph(2, [(0, 1), (1, 0)]), 1, [1, 100]) == [0]
    g = ObstructionGraph(4, [(0, 1), (1, 3), (3, 0), (3, 2)])
    assert removal_order(g, 2, [5, 9, 1, 7]) == [1, 3, 0]  # 1 first, then 1's successor 3, then 0
    # a chain: obstructors before what they obstruct
    assert removal_order(ObstructionGraph(4, [(3, 1), (1, 0), (2, 0)]), 0, [1, 1, 1, 1]) in ([3, 1, 2], [2, 3, 1], [3, 2, 1])
    with pytest.raises(ValueError, match="visible_pixels"):
        removal_order(g, 2, [1, 2])


def test_hand_built_two_cycle_episode_follows_the_rule(two_box_stack):
    scene = PickingScene.make(3, CONFIG, build=stack(sizes=((0.06, 0.06, 0.015), (0.02, 0.02, 0.015), (0.02, 0.02, 0.015)),
                                                   offsets=((0, 0), (-0.03, 0), (0.03, 0))))
    assert scene.scene.n == 3
    # as if the two small boxes on the plate were interlocked: a 2-cycle between them, both on the plate
    scene.scene.edges = np.array([[1, 2], [2, 1], [1, 0], [2, 0]])
    first = 1 if scene._visible[1] >= scene._visible[2] else 2
    episode = run_episode(scene, 0, "oracle")
    assert episode.removed == [first, 3 - first] and episode.success


def test_same_seed_same_episode_byte_for_byte():
    config = SceneConfig(family="bin", image_size=96)
    runs = []
    for _ in range(2):
        scene = PickingScene.make(11, config, n_objects=6)
        target = choose_target(scene, np.random.default_rng(0))
        assert target is not None
        runs.append(json.dumps([run_episode(scene, target, p).as_dict() for p in ("oracle", "random", "depth")]))
    assert runs[0] == runs[1]


def test_summary_and_bad_parameters(two_box_stack):
    episodes = [run_episode(two_box_stack, 0, p) for p in ("oracle", "direct")]
    s = summarise(episodes)
    assert s["success"] == 0.5 and s["removed"] == 0.5 and s["episodes"] == 2
    with pytest.raises(ValueError, match="policy"):
        run_episode(two_box_stack, 0, "greedy")
    with pytest.raises(ValueError, match="target"):
        run_episode(two_box_stack, 5, "oracle")
    with pytest.raises(ValueError, match="perception"):
        run_episode(two_box_stack, 0, "gn")
    with pytest.raises(ValueError, match="lift_m"):
        PickingConfig(lift_m=0)
    with pytest.raises(ValueError, match="move_tolerance_m"):
        PickingConfig(move_tolerance_m=0.1)
    with pytest.raises(ValueError, match="settle_steps"):
        PickingConfig(settle_steps=-1)


def test_a_perfect_perception_plans_as_the_oracle():
    """The learned policies' plumbing: detections in another order, mapped back to objects by IoU."""
    scene = PickingScene.make(4, SceneConfig(family="bin", image_size=128), n_objects=8)
    target = choose_target(scene, np.random.default_rng(1))
    perm = np.random.default_rng(2).permutation(scene.scene.n)  # detection k is object perm[k]
    inverse = np.argsort(perm)

    class Truth:  # what a perfect detector and relationship model would say at the start
        calls = 0

        def __call__(self, rgb):
            Truth.calls += 1
            return scene.scene.boxes[perm], scene.graph.relabel(inverse)

    oracle = run_episode(scene, target, "oracle")
    learned = run_episode(scene, target, "gn", perception=Truth())
    assert learned.removed == oracle.removed and learned.success == oracle.success
    assert learned.observations == 1 and learned.target_missed == 0 and Truth.calls == 1


def test_a_learned_policy_that_misses_the_target_lifts_at_once(two_box_stack):
    nothing = lambda rgb: (np.zeros((0, 4), np.float32), ObstructionGraph(0))
    episode = run_episode(two_box_stack, 0, "gn_closed", perception=nothing)
    assert episode.removed == [] and episode.target_missed == 1 and not episode.success
