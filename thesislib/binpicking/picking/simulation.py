"""Does a predicted obstruction graph help a robot pick? Episodes in the physics simulator
(notebook 09, beyond the thesis).

**The task.** A scene is built again from its seed (:func:`~thesislib.binpicking.sim.scenes.build_scene`
gives the same settled simulation that :func:`~thesislib.binpicking.sim.scenes.simulate_scene`
labelled) and a *target*, an object with at least one obstructor in the ground truth, is chosen.
A policy names the objects to remove before the target is lifted, in order. Removing an object
is the lift label's gripper (:func:`~thesislib.binpicking.sim.scenes.raise_body`: a fixed constraint
raised by ``lift_m`` at a bounded force), then the object is taken out of the simulation and the
rest settle for ``settle_steps``. A pick *fails* when the object rises less than ``lift_m -
move_tolerance_m`` (something pins it); it is taken out all the same (the robot tries again), and
the failure is counted.

**Success.** The target, lifted by the same gripper, rises by at least ``lift_m -
move_tolerance_m`` while no object left in the scene moves by more than ``move_tolerance_m`` (the
lift label's test of what moves, and a test that the target rose). "Every object" includes those
too hidden to be vertices of the labelled scene (fewer than ``min_visible_pixels``): they are in
the simulation, no policy can see or remove them, and their motion counts. **Costs**: the objects
removed, those of them that the ground truth did not require (not in
``must_clear_before(target)``), the pick failures, and the *disturbance*: for every object other
than the target, how far it has moved from where the episode found it, measured just before it is
picked or, for an object still there, at the end of the target's lift, summed. So an object that a
pick drags along costs its displacement even when it is removed later, and the order of removals
shows in the cost.

**Planning from a graph**: :func:`~.removal.removal_order`, obstructors first, cycles broken
at their most visible member.

**Policies** (:data:`POLICIES`): ``oracle`` plans on the ground-truth graph; ``gn`` and
``baseline`` on the graph that notebook 03's models predict on the detector's boxes
(:class:`Perception`), open-loop (planned once) or, as ``gn_closed`` and ``baseline_closed``,
closed-loop (the scene rendered, detected and predicted again after each pick, and the first
object of the new plan removed); ``depth`` removes every object whose axis-aligned bounding box
overlaps the target's in the horizontal plane and whose centre is higher than the target's,
top-most first (a practitioner's rule, here with the simulator's exact geometry as its depth
sensor); ``random`` removes as many objects as the oracle, drawn at random among the others;
``direct`` lifts the target at once; ``gn_budget`` and ``baseline_budget`` remove, open-loop, each
model's ``k`` likeliest ancestors of the target, ``k`` the oracle's count of removals in that
episode (:mod:`~thesislib.binpicking.picking.budget`). ``everything`` removes every other visible object, top-most
first: the most removals any policy makes, which succeeds unless an object too hidden to be seen
(and so to be removed) rests on the target.

A learned policy maps its detections to objects by the one-to-one IoU >= 0.5 assignment of the
metrics of Section 3.5 against the objects' visible boxes in the same render (the simulator's
knowledge of which object a grasp at a box would meet). A detection with no object (a false
positive) is a grasp at nothing: it is skipped, at no cost. When no detection is the target, the
policy has nothing to plan with and lifts the target at once (counted as ``target_missed``).
"""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from functools import partial
from typing import Callable

import numpy as np
from ...simulator import pybullet as pb
import torch

from ...arguments import integer, number
from ...graphs import ObstructionGraph
from ...graphs.metrics import assign_vertices
from ...stats import EXPLORATORY, compare, compare_successes, estimate
from ...training import device_of
from ..detection.detector import detect, feature_maps
from .budget import budget_plan
from .clusters import cluster_members
from .policies import BUDGET, POLICIES, learned_model
from .removal import removal_order
from ..sim.scenes import (Scene, SceneConfig, build_scene, mask_boxes, positions, raise_body, render_and_label,
                          render_view)



@dataclass(frozen=True)
class PickingConfig:
    """The gripper and the physics of an episode (the lift label's values by default)."""

    lift_m: float = SceneConfig.lift_m
    move_tolerance_m: float = SceneConfig.move_tolerance_m
    lift_steps: int = 120
    max_force: float = 20.0  # newtons
    settle_steps: int = 240  # 1 s at 240 Hz after each removal
    max_picks: int = 30  # removals before the target is lifted, at most

    def __post_init__(self):
        for name in ("lift_m", "move_tolerance_m", "max_force"):
            number(name, getattr(self, name), low=0, open_low=True)
        if self.move_tolerance_m >= self.lift_m:
            raise ValueError(f"move_tolerance_m ({self.move_tolerance_m}) must be smaller than lift_m ({self.lift_m})")
        for name, low in (("lift_steps", 1), ("settle_steps", 0), ("max_picks", 0)):
            integer(name, getattr(self, name), low=low)


def _footprints(client: int, bodies: list[int]) -> np.ndarray:
    """``(n, 6)`` axis-aligned bounding boxes ``x0, y0, z0, x1, y1, z1`` of the bodies."""
    return np.array([np.concatenate(pb.getAABB(b, physicsClientId=client)) for b in bodies]).reshape(-1, 6)


def above_target(client: int, bodies: list[int], candidates: list[int], target: int) -> list[int]:
    """The ``depth`` rule: the candidates whose bounding box overlaps the target's in x and y and
    whose centre lies higher, top-most (highest top) first."""
    box = _footprints(client, bodies)
    t = box[target]
    over = [v for v in candidates if v != target
            and box[v, 0] < t[3] and t[0] < box[v, 3] and box[v, 1] < t[4] and t[1] < box[v, 4]
            and box[v, 2] + box[v, 5] > t[2] + t[5]]
    return sorted(over, key=lambda v: (-box[v, 5], v))


@dataclass
class Perception:
    """Notebook 03's pipeline on one render: the detector's boxes kept from ``score_threshold``,
    the relationship ``model`` on the detector's maps, and the edges of probability at least
    ``edge_threshold`` (chosen on the validation scenes with the detector's boxes)."""

    detector: torch.nn.Module
    model: torch.nn.Module
    score_threshold: float
    edge_threshold: float
    image_size: int

    @torch.no_grad()
    def scored(self, rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The kept boxes of one render, the ordered pairs the model scores on them and their
        probabilities: every edge threshold's graph from one forward pass."""
        image = torch.from_numpy(np.ascontiguousarray(rgb)).permute(2, 0, 1)[None]
        boxes, scores = detect(self.detector, image)[0]
        boxes = boxes[scores >= self.score_threshold]
        if len(boxes) < 2:
            return boxes, np.zeros((0, 2), np.int64), np.zeros(0)
        features = feature_maps(self.detector, image, dtype=torch.float16).float()  # as notebook 03 stores them
        device = device_of(self.model)
        self.model.eval()
        (pairs, logits), = self.model(features.to(device), [torch.as_tensor(boxes).to(device)], self.image_size)
        return boxes, pairs.cpu().numpy().reshape(-1, 2), torch.sigmoid(logits).cpu().numpy()

    def __call__(self, rgb: np.ndarray) -> tuple[np.ndarray, ObstructionGraph]:
        boxes, pairs, p = self.scored(rgb)
        return boxes, ObstructionGraph(len(boxes), pairs[p >= self.edge_threshold])


@dataclass
class Episode:
    """What one policy did on one scene and target, and how it went."""

    policy: str
    family: str
    seed: int
    target: int
    success: bool
    removed: list[int]
    unnecessary: int
    failed_picks: int
    disturbance_m: float
    target_rise_m: float
    max_moved_m: float  # the largest displacement of a remaining object during the target's lift
    target_missed: int = 0  # observations in which no detection was the target (learned policies)
    observations: int = 0
    hidden: int = 0  # objects in the simulation too hidden to be vertices (never removable)
    stopped_at_max_picks: bool = False

    def as_dict(self) -> dict:
        return asdict(self)


Builder = Callable[[], tuple[int, list[int], list[str], dict]]


@dataclass
class PickingScene:
    """A labelled scene, the body of each of its objects, and how to build its simulation again
    (``build``: ``() -> (client, bodies, kinds, camera)``, by default
    :func:`~thesislib.binpicking.sim.scenes.build_scene` of the seed) to act in it."""

    seed: int
    config: SceneConfig
    scene: Scene
    bodies: list[int]
    build: Builder
    _visible: np.ndarray = field(init=False, repr=False)

    @classmethod
    def make(cls, seed: int, config: SceneConfig, n_objects: int | None = None,
             build: Builder | None = None) -> "PickingScene":
        """Scene ``seed`` labelled as the data sets label it (or the one ``build`` makes)."""
        build = build or partial(build_scene, seed, n_objects, config)
        client, bodies, kinds, camera = build()
        try:
            scene, kept = render_and_label(client, bodies, camera, config, kinds, seed=int(seed))
        finally:
            pb.disconnect(physicsClientId=client)
        return cls(seed, config, scene, kept, build)

    def __post_init__(self):
        self._visible = self.scene.visible_masks.reshape(self.scene.n, -1).sum(1)

    @property
    def graph(self) -> ObstructionGraph:
        return self.scene.graph

    def targets(self) -> list[int]:
        """The objects with at least one obstructor in the ground truth."""
        return sorted(set(self.scene.edges[:, 1].tolist()))

    def difficulty(self, target: int) -> dict[str, bool]:
        """The target's hard cases (Section 3.2's tags): on a cycle, an obstruction of it with an
        occluded boundary, an obstruction of it that is a small overlap."""
        tags = self.scene.tags
        into = [k for k, (_, j) in enumerate(self.scene.edges.tolist()) if j == target]
        on_cycle = any(len(c) > 1 and target in c for c in self.graph.strongly_connected_components())
        return {"cycle": bool(on_cycle),
                "occluded_boundary": any(tags["occluded_boundary_fraction"][k] > 0 for k in into),
                "small_overlap": any(tags["small_overlap"][k] for k in into)}

    @contextmanager
    def live(self):
        """The scene's simulation built again (the caller acts in it), disconnected afterwards:
        ``(client, hidden)``, ``hidden`` the bodies in it that are not vertices (too hidden)."""
        client, bodies, _, _ = self.build()
        try:
            if not set(self.bodies) <= set(bodies):
                raise RuntimeError(f"scene {self.seed} did not build again as it was labelled")
            yield client, [b for b in bodies if b not in self.bodies]
        finally:
            pb.disconnect(physicsClientId=client)

    def observe(self, client: int, remaining: list[int]) -> tuple[np.ndarray, np.ndarray, list[int]]:
        """A render of the scene as it is: the image, the visible boxes of the objects that show
        and which objects those are."""
        rgb, _, seg = render_view(client, self.scene.camera, self.config.image_size)
        shown = [v for v in remaining if (seg == self.bodies[v]).sum() >= self.config.pixels(self.config.min_visible_pixels)]
        return rgb, mask_boxes(np.stack([seg == self.bodies[v] for v in shown]) if shown else np.zeros((0, *seg.shape), bool)), shown


def _objects(truth: np.ndarray, boxes: np.ndarray, shown: list[int]) -> np.ndarray:
    """The object each detected box is (-1: none), by the one-to-one IoU >= 0.5 assignment to the
    visible boxes ``truth`` of the objects ``shown``."""
    _, pred_to_obj = assign_vertices(truth, boxes, 0.5)
    return np.array([shown[k] if k >= 0 else -1 for k in pred_to_obj], dtype=np.int64)


def _plan_of(boxes: np.ndarray, graph: ObstructionGraph, objects: np.ndarray, target: int) -> tuple[list[int], bool]:
    """The removals planned on a predicted graph, as objects; ``False`` when no box is the target."""
    hits = np.flatnonzero(objects == target)
    if not len(hits):
        return [], False
    area = (boxes[:, 2] - boxes[:, 0]) * (boxes[:, 3] - boxes[:, 1])
    plan = removal_order(graph, int(hits[0]), area)
    return [int(objects[d]) for d in plan if objects[d] >= 0], True


def _learned_plan(scene: PickingScene, client: int, remaining: list[int], target: int,
                  perception: Perception) -> tuple[list[int], bool]:
    """The plan of a learned policy on a fresh render, as objects; ``False`` when the target is
    not among the detections."""
    rgb, truth, shown = scene.observe(client, remaining + [target])
    boxes, graph = perception(rgb)
    return _plan_of(boxes, graph, _objects(truth, boxes, shown), target)


def planned_removals(scene: PickingScene, target: int, perception: Perception, thresholds,
                     config: "PickingConfig" = None) -> list[int]:
    """How many objects an open-loop learned policy would remove before lifting ``target`` at each
    edge threshold of ``thresholds``: its plan on the start scene's render, capped at
    ``max_picks``, without playing it (no physics after the render). Notebook 09 matches the
    models' thresholds with it on validation scenes."""
    config = config or PickingConfig()
    others = [v for v in range(scene.scene.n) if v != target]
    with scene.live() as (client, _):
        rgb, truth, shown = scene.observe(client, others + [target])
    boxes, pairs, p = perception.scored(rgb)
    objects = _objects(truth, boxes, shown)
    return [min(config.max_picks, len(_plan_of(boxes, ObstructionGraph(len(boxes), pairs[p >= t]), objects, target)[0]))
            for t in thresholds]


def matched_threshold(removals: np.ndarray, thresholds, goal: float, default: float) -> float:
    """The threshold of ``thresholds`` whose mean planned removals over episodes (``removals``:
    ``(episodes, thresholds)``) lie nearest ``goal``; ties go to the one nearest ``default``."""
    means = np.asarray(removals, float).reshape(-1, len(thresholds)).mean(0)
    best = min(range(len(thresholds)), key=lambda i: (round(abs(means[i] - goal), 9), abs(thresholds[i] - default)))
    return float(thresholds[best])


def movers(scene: PickingScene, target: int, config: PickingConfig = PickingConfig()) -> set[int]:
    """The objects of ``scene`` (vertices) that move by more than ``move_tolerance_m`` when
    ``target`` is lifted at once in the start scene, by the episodes' gripper: the lift label of
    that target, what physically has to go before it (notebook 09's "unnecessary" removals are the
    others)."""
    others = [v for v in range(scene.scene.n) if v != target]
    with scene.live() as (client, _):
        before = positions(client, [scene.bodies[v] for v in others])
        raise_body(client, scene.bodies[target], config.lift_m, config.lift_steps, config.max_force)
        after = positions(client, [scene.bodies[v] for v in others])
    moved = np.linalg.norm(after - before, axis=1) > config.move_tolerance_m
    return {v for v, m in zip(others, moved) if m}


def run_episode(scene: PickingScene, target: int, policy: str, config: PickingConfig = PickingConfig(),
                perception: Perception | None = None, needed: set[int] | None = None,
                graph: ObstructionGraph | None = None) -> Episode:
    """One episode of ``policy`` on ``scene`` and ``target`` (see the module's doc); the same
    arguments give the same episode. A removal is *unnecessary* when its object is not in
    ``needed`` (default: what the ground-truth graph says must be cleared first; notebook 09 passes
    the physical :func:`movers`). ``graph``: the graph the ``oracle`` plans on instead of the ground
    truth (notebook 09's dose–response passes it with errors injected, :mod:`~.dose`)."""
    if policy not in POLICIES:
        raise ValueError(f"policy must be one of {', '.join(POLICIES)}; got {policy!r}")
    integer("target", target, low=0, high=scene.scene.n - 1, unit="(an object of the scene)")
    if learned_model(policy) and perception is None:
        raise ValueError(f"policy {policy!r} needs a perception (the detector and a relationship model)")
    if graph is not None and (policy != "oracle" or graph.n != scene.scene.n):
        raise ValueError(f"graph is the oracle's plan on {scene.scene.n} objects; got policy {policy!r} "
                         f"and a graph on {graph.n}")
    planned_on = scene.graph if graph is None else graph
    needed = scene.graph.must_clear_before(target) if needed is None else needed
    others = [v for v in range(scene.scene.n) if v != target]
    with scene.live() as (client, hidden):
        bodies = [scene.bodies[v] for v in others] + hidden  # every object but the target, seen or not
        start = positions(client, bodies)
        moved_by = np.zeros(len(bodies))  # displacement from the start, frozen when an object is picked
        remaining, removed, failed, missed, looks = list(others), [], 0, 0, 0

        def plan() -> list[int]:
            nonlocal missed, looks
            if policy == "oracle":
                return removal_order(planned_on, target, scene._visible)
            if policy == "depth":
                return above_target(client, scene.bodies, remaining, target)
            if policy == "everything":
                above = above_target(client, scene.bodies, remaining, target)
                tops = _footprints(client, scene.bodies)[:, 5]
                return above + sorted(set(remaining) - set(above), key=lambda v: (-tops[v], v))
            if policy == "random":
                rng = np.random.default_rng([scene.seed, target, 7])
                k = len(removal_order(scene.graph, target, scene._visible))
                return [others[i] for i in rng.permutation(len(others))[:k]]
            if policy == "direct":
                return []
            looks += 1
            if policy in BUDGET:  # open-loop, the oracle's count of removals (picking.budget)
                rgb, truth, shown = scene.observe(client, remaining + [target])
                boxes, pairs, p = perception.scored(rgb)
                k = len(removal_order(scene.graph, target, scene._visible))
                out, found = budget_plan(boxes, pairs, p, _objects(truth, boxes, shown), target, k)
                missed += not found
                return out
            out, found = _learned_plan(scene, client, remaining, target, perception)
            missed += not found
            return out

        queue = plan()
        while queue and len(removed) < config.max_picks:
            v = queue.pop(0)
            if v not in remaining:
                continue
            k = others.index(v)
            moved_by[k] = np.linalg.norm(positions(client, [scene.bodies[v]])[0] - start[k])
            rise = raise_body(client, scene.bodies[v], config.lift_m, config.lift_steps, config.max_force)
            failed += rise < config.lift_m - config.move_tolerance_m
            pb.removeBody(scene.bodies[v], physicsClientId=client)
            remaining.remove(v)
            removed.append(v)
            for _ in range(config.settle_steps):
                pb.stepSimulation(physicsClientId=client)
            if policy.endswith("_closed"):
                queue = plan()
        stopped = bool(queue) and len(removed) >= config.max_picks
        left = [k for k, v in enumerate(others) if v in remaining] + list(range(len(others), len(bodies)))
        before = positions(client, [bodies[k] for k in left])
        rise = raise_body(client, scene.bodies[target], config.lift_m, config.lift_steps, config.max_force)
        after = positions(client, [bodies[k] for k in left])
    moved = np.linalg.norm(after - before, axis=1)
    moved_by[left] = np.linalg.norm(after - start[left], axis=1)
    max_moved = float(moved.max()) if len(moved) else 0.0
    return Episode(policy=policy, family=scene.config.family, seed=scene.seed, target=int(target),
                   success=bool(rise >= config.lift_m - config.move_tolerance_m and max_moved <= config.move_tolerance_m),
                   removed=removed, unnecessary=int(sum(v not in needed for v in removed)), failed_picks=int(failed),
                   disturbance_m=float(moved_by.sum()), target_rise_m=float(rise), max_moved_m=max_moved,
                   target_missed=int(missed), observations=int(looks), hidden=len(hidden), stopped_at_max_picks=stopped)


def choose_target(scene: PickingScene, rng: np.random.Generator) -> int | None:
    """One obstructed object of ``scene`` at random (``None`` when nothing is obstructed)."""
    targets = scene.targets()
    return int(rng.choice(targets)) if targets else None


def choose_targets(scene: PickingScene, rng: np.random.Generator, k: int = 1) -> list[int]:
    """Up to ``k`` obstructed objects of ``scene`` (none when nothing is obstructed): one on a cycle
    first where any lies on one (the hard case the labels keep, rare at random), then the others
    in an order drawn from ``rng``."""
    integer("k", k, low=1)
    targets = scene.targets()
    if not targets:
        return []
    order = [int(t) for t in rng.permutation(targets)]
    cyclic = [t for t in order if scene.difficulty(t)["cycle"]]
    return (cyclic[:1] + [t for t in order if t not in cyclic[:1]])[:k]


OUTCOMES = {"success": lambda e: e.success, "removed": lambda e: len(e.removed), "unnecessary": lambda e: e.unnecessary,
            "disturbance_m": lambda e: e.disturbance_m, "failed_picks": lambda e: e.failed_picks,
            "target_missed": lambda e: e.target_missed > 0, "stopped_at_max_picks": lambda e: e.stopped_at_max_picks}


def outcomes(runs: list[list[Episode]], key: str) -> np.ndarray:
    """``(runs, episodes)`` of one outcome (:data:`OUTCOMES`) of a policy's episodes, one list of
    episodes per model run (one list for a policy without a model)."""
    return np.array([[float(OUTCOMES[key](e)) for e in eps] for eps in runs]).reshape(len(runs), -1)


def summarise(runs: list[list[Episode]]) -> dict:
    """Mean outcomes of one policy over all its runs and episodes (the results file's
    ``policies``): success rate, removals, unnecessary removals, disturbance, failed picks."""
    n = len(runs[0]) if runs else 0
    mean = lambda key: float(outcomes(runs, key).mean()) if n else None
    return {"success": mean("success"), "removed": mean("removed"), "unnecessary": mean("unnecessary"),
            "disturbance_m": mean("disturbance_m"), "failed_picks": mean("failed_picks"), "episodes": n, "runs": len(runs)}


def _runs_items(values) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    return arr[None] if arr.ndim == 1 else arr


def mean_interval(values, clusters=None) -> dict:
    """The mean of a policy's per-episode outcomes ``(episodes,)`` or ``(runs, episodes)`` with its
    95 % interval over episodes (and runs): :func:`thesislib.stats.estimate`; with ``clusters``
    (one label per episode: several targets of one scene), the clusters are resampled whole."""
    arr = _runs_items(values)
    members = cluster_members(clusters, arr.shape[1])
    pick = lambda i: np.concatenate([members[j] for j in i])
    est = estimate(lambda r, i: arr[np.ix_(r, pick(i))].mean(), arr.shape[0], len(members))
    return est.as_dict()


def compare_policies(better, worse, lower_is_better: bool = False, learned: bool = False, *,
                     confidence: float = 0.95, smallest_effect: float | None = None, clusters=None) -> dict:
    """``better`` against ``worse``, per-episode outcomes of the same episodes, ``(episodes,)`` for
    a policy with no trained model or ``(runs, episodes)`` for one run per model seed (an arm of one
    run is repeated to pair with the other's runs). 0/1 outcomes (success) go through
    :func:`thesislib.stats.compare_successes` (with one run, the exact sign test on the discordant
    episodes), other outcomes through :func:`thesislib.stats.compare` (paired by seed and episode;
    with one run, the episodes' interval). When an arm is a ``learned`` policy with a single trained
    model the interval is conditional on that model and the row is ``"exploratory"``: no verdict
    from one run. ``interval_over`` says which; ``confidence`` is the family's level. ``clusters``
    (one label per episode: several targets of one scene) keeps each cluster whole: successes
    through ``compare_successes(clusters=…)``, other outcomes as each cluster's mean weighted by its
    episodes."""
    a, b = _runs_items(better), _runs_items(worse)
    if a.shape[1] != b.shape[1]:
        raise ValueError(f"both policies must be scored on the same episodes: {a.shape[1]} and {b.shape[1]}")
    runs = max(len(a), len(b))
    a, b = (np.repeat(x, runs, axis=0) if len(x) == 1 else x for x in (a, b))
    if len(a) != len(b):
        raise ValueError(f"runs of the two policies differ: {len(a)} and {len(b)}")
    binary = bool(np.all((a == 0) | (a == 1)) and np.all((b == 0) | (b == 1)))
    single_run = EXPLORATORY if learned else "judged"
    if binary and not lower_is_better:
        c = compare_successes(a, b, confidence=confidence, smallest_effect=smallest_effect, single_run=single_run,
                              clusters=None if clusters is None else np.asarray(clusters).reshape(-1))
    else:
        members = cluster_members(clusters, a.shape[1])
        means = lambda x: np.stack([x[:, m].mean(1) for m in members], axis=1)
        c = compare(means(a), means(b), lower_is_better=lower_is_better, confidence=confidence,
                    smallest_effect=smallest_effect, single_run=single_run,
                    weights=None if clusters is None else [len(m) for m in members])
    whole = "" if clusters is None else ", scenes kept whole"
    if runs >= 2:
        return {**c.as_dict(), "interval_over": "model seeds and episodes" + whole}
    if learned:
        return {**c.as_dict(), "interval_over": "episodes, one trained model (no verdict from a single run)" + whole}
    if binary and not lower_is_better:
        return {**c.as_dict(), "interval_over": "episodes (exact sign test)" if clusters is None else
                "scenes (the clusters' jackknife, widened to the exact sign test on the scenes)"}
    return {**c.as_dict(), "interval_over": "episodes" + whole}
