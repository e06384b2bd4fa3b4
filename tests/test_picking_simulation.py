"""The picking episodes of notebook 09: planning from graphs, the gripper, and the policies on
hand-built scenes whose outcome is known."""

import json

import numpy as np
import pybullet as pb
import pytest

from thesislib.binpicking.picking.simulation import (PickingConfig, PickingScene, choose_target, compare_policies,
                                                     matched_threshold, mean_interval, planned_removals, removal_order,
                                                     run_episode, summarise)
from thesislib.binpicking.sim.scenes import SceneConfig, _camera, new_client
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


def test_everything_succeeds_with_the_most_removals(two_box_stack):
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
    # a plate with a small box (1) and a larger one (2) on it: the larger shows more pixels
    scene = PickingScene.make(3, CONFIG, build=stack(sizes=((0.06, 0.06, 0.015), (0.015, 0.015, 0.015), (0.025, 0.025, 0.015)),
                                                   offsets=((0, 0), (-0.03, 0), (0.03, 0))))
    assert scene.scene.n == 3 and scene._visible[2] > scene._visible[1]
    # as if the two boxes on the plate were interlocked: a 2-cycle between them, both on the plate
    scene.scene.edges = np.array([[1, 2], [2, 1], [1, 0], [2, 0]])
    episode = run_episode(scene, 0, "oracle")
    assert episode.removed == [2, 1] and episode.success  # the more visible member of the cycle first, not index order
    scene.scene.edges = np.array([[1, 2], [2, 1], [1, 0]])  # only 1 lies on the plate; 2 obstructs it through the cycle
    assert run_episode(scene, 0, "oracle").removed == [2, 1]


def tiny_perception(image_size):
    """A real detector and graph network, untrained (the plumbing, not the skill)."""
    import torch

    from thesislib.binpicking.detection.detector import make_detector
    from thesislib.binpicking.picking.simulation import Perception
    from thesislib.binpicking.relations.arms import make_model

    torch.manual_seed(0)
    return Perception(make_detector(image_size, channels=8, width=4), make_model("gn", 4, 2.0, in_channels=8),
                      score_threshold=0.0, edge_threshold=0.5, image_size=image_size)


def test_same_seed_same_episode_byte_for_byte():
    config = SceneConfig(family="bin", image_size=96)
    perception = tiny_perception(96)
    runs = []
    for _ in range(2):
        scene = PickingScene.make(11, config, n_objects=6)
        target = choose_target(scene, np.random.default_rng(0))
        assert target is not None
        episodes = [run_episode(scene, target, p) for p in ("oracle", "random", "depth", "everything")]
        episodes.append(run_episode(scene, target, "gn_closed", perception=perception))
        runs.append(json.dumps([e.as_dict() for e in episodes]))
    assert runs[0] == runs[1]
    assert json.loads(runs[0])[-1]["observations"] >= 1  # the real detector and model saw the renders


def test_summary_and_bad_parameters(two_box_stack):
    episodes = [run_episode(two_box_stack, 0, p) for p in ("oracle", "direct")]
    s = summarise([episodes])
    assert s["success"] == 0.5 and s["removed"] == 0.5 and s["episodes"] == 2 and s["runs"] == 1
    assert summarise([episodes, episodes[::-1]])["runs"] == 2
    with pytest.raises(ValueError, match="policy"):
        run_episode(two_box_stack, 0, "greedy")
    for bad in (5, -1, 1.0, True):
        with pytest.raises(ValueError, match="target must be an integer in"):
            run_episode(two_box_stack, bad, "oracle")
    with pytest.raises(ValueError, match="perception"):
        run_episode(two_box_stack, 0, "gn")
    with pytest.raises(ValueError, match="lift_m"):
        PickingConfig(lift_m=0)
    with pytest.raises(ValueError, match="move_tolerance_m"):
        PickingConfig(move_tolerance_m=0.1)
    with pytest.raises(ValueError, match="settle_steps"):
        PickingConfig(settle_steps=-1)


def test_disturbance_counts_what_a_pick_drags_along():
    """Removing the bottom box first drags the top one (removed next): the order shows in the cost."""
    three = PickingScene.make(5, CONFIG, build=stack(sizes=((0.05, 0.05, 0.02), (0.04, 0.04, 0.015), (0.025, 0.025, 0.015)),
                                                   offsets=((0, 0), (0.005, 0), (0.01, 0)), extra=((0.02, 0.02, 0.02, 0.15, 0.1),)))
    good = run_episode(three, 3, "everything")  # top-most first: nothing is dragged
    three.scene.edges = np.array([[0, 3]])  # a label that makes the oracle lift the bottom box first
    bad = run_episode(three, 3, "oracle")
    assert good.success and bad.removed == [0]
    assert bad.disturbance_m > 0.05 > good.disturbance_m  # the two boxes on the bottom one rode up with it


def test_policy_comparisons():
    better, worse = np.array([1, 1, 0, 1, 1, 0, 1, 1.0]), np.array([0, 1, 0, 0, 1, 0, 0, 1.0])
    c = compare_policies(better, worse)
    # successes of one run: the exact sign test (3 of 3 discordant episodes decide nothing)
    assert c["effect"] == pytest.approx(0.375) and c["low"] < 0.375 < c["high"]
    assert c["interval_over"] == "episodes (exact sign test)" and c["verdict"] == "inconclusive"
    assert compare_policies(worse, better)["effect"] == pytest.approx(-0.375)
    assert compare_policies(worse, better, lower_is_better=True)["effect"] == pytest.approx(0.375)
    one_model = compare_policies(better, worse, learned=True)
    assert one_model["verdict"] == "exploratory" and one_model["effect"] == c["effect"]
    decided = compare_policies(np.ones(16), np.zeros(16))  # 16 of 16 discordant: p = 2^-16
    assert decided["verdict"] == "agrees" and decided["method"] == "exact sign test"
    removals = compare_policies(np.array([1, 2, 1, 3.0]), np.array([2, 4, 2, 5.0]), lower_is_better=True)
    assert removals["method"] == "jackknife" and removals["effect"] == pytest.approx(1.5)
    # three model runs against a policy without a model: the latter is repeated to pair with them
    runs = np.stack([better, better, np.roll(better, 1)])
    seeded = compare_policies(runs, worse, learned=True)
    assert seeded["n"] == 3 and seeded["interval_over"] == "model seeds and episodes"
    assert seeded["effect"] == pytest.approx(runs.mean() - worse.mean())
    with pytest.raises(ValueError, match="same episodes"):
        compare_policies(better, worse[:4])
    m = mean_interval(better)
    assert m["value"] == pytest.approx(0.75) and m["low"] < 0.75 < m["high"] and m["items"] == 8
    assert not np.isfinite(mean_interval(np.ones(5))["low"])  # no spread: no interval, never certainty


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


def test_planned_removals_follow_the_edge_threshold_without_playing_the_episode():
    """The open-loop plan of a perfect perception at each threshold: its edges score 0.9, every
    other pair 0.2, so thresholds up to 0.2 plan on the complete graph, those up to 0.9 the
    oracle's plan, and those above no removal at all."""
    scene = PickingScene.make(4, SceneConfig(family="bin", image_size=128), n_objects=8)
    target = choose_target(scene, np.random.default_rng(1))
    perm = np.random.default_rng(2).permutation(scene.scene.n)
    inverse = np.argsort(perm)

    class Scored:
        def scored(self, rgb):
            n = scene.scene.n
            pairs = np.array([(a, b) for a in range(n) for b in range(n) if a != b])
            edges = {tuple(e) for e in scene.graph.relabel(inverse).edges.tolist()}
            return scene.scene.boxes[perm], pairs, np.array([0.9 if tuple(q) in edges else 0.2 for q in pairs.tolist()])

    oracle = run_episode(scene, target, "oracle")
    counts = planned_removals(scene, target, Scored(), [0.1, 0.5, 0.9, 0.95])
    assert counts == [scene.scene.n - 1, len(oracle.removed), len(oracle.removed), 0]
    capped = planned_removals(scene, target, Scored(), [0.1], PickingConfig(max_picks=2))
    assert capped == [min(2, scene.scene.n - 1)]



def test_at_the_oracles_budget_a_perfect_ranking_removes_the_oracles_objects_and_a_noisy_one_as_many():
    """The budget policies: a perception whose true edges score 0.9 and every other pair less removes,
    at the oracle's count, exactly the oracle's objects; one that ranks the pairs at random removes
    as many objects as the oracle (or every candidate it has, if fewer), others."""
    scene = PickingScene.make(4, SceneConfig(family="bin", image_size=128), n_objects=8)
    target = choose_target(scene, np.random.default_rng(1))
    perm = np.random.default_rng(2).permutation(scene.scene.n)
    inverse = np.argsort(perm)
    n = scene.scene.n
    pairs = np.array([(a, b) for a in range(n) for b in range(n) if a != b])

    class Scored:
        def __init__(self, probabilities):
            self.probabilities = probabilities

        def scored(self, rgb):
            return scene.scene.boxes[perm], pairs, self.probabilities

    edges = {tuple(e) for e in scene.graph.relabel(inverse).edges.tolist()}
    true = np.array([0.9 if tuple(q) in edges else 0.2 for q in pairs.tolist()])
    oracle = run_episode(scene, target, "oracle")
    perfect = run_episode(scene, target, "gn_budget", perception=Scored(true))
    assert set(perfect.removed) == set(oracle.removed) and len(perfect.removed) == len(oracle.removed)
    assert perfect.observations == 1 and perfect.target_missed == 0
    noisy = run_episode(scene, target, "baseline_budget",
                        perception=Scored(np.random.default_rng(3).random(len(pairs))))
    assert len(noisy.removed) == len(oracle.removed)  # every pair is scored: every object is a candidate
    nothing = type("Nothing", (), {"scored": lambda self, rgb: (np.zeros((0, 4), np.float32), np.zeros((0, 2), np.int64),
                                                                np.zeros(0))})()
    missed = run_episode(scene, target, "gn_budget", perception=nothing)
    assert missed.removed == [] and missed.target_missed == 1

def test_the_matched_threshold_removes_as_many_as_the_goal():
    removals = np.array([[3, 2, 1, 0], [5, 2, 2, 0]])  # two episodes, four thresholds
    grid = [0.2, 0.4, 0.6, 0.8]
    assert matched_threshold(removals, grid, goal=2.0, default=0.5) == 0.4
    assert matched_threshold(removals, grid, goal=1.4, default=0.5) == 0.6  # nearest mean: 1.5
    assert matched_threshold(removals, grid, goal=3.5, default=0.5) == 0.2  # means 4, 2, 1.5, 0
    assert matched_threshold(removals, grid, goal=3.0, default=0.5) == 0.4  # 4 and 2 tie: nearest the default
    ties = np.array([[2, 2, 2, 2]])
    assert matched_threshold(ties, grid, goal=2.0, default=0.75) == 0.8  # ties: nearest the default
