"""Simulated cluttered scenes with directed obstruction labels (thesis Section 3.2).

A scene is made in a fresh headless PyBullet client (DIRECT mode, TinyRenderer): objects are
dropped with random poses into the tray (``family="bin"``, seen from above) or onto a plane
(``family="table"``, seen obliquely), left to settle, and rendered. Each object is then rendered
alone (every other body moved out of view) for its amodal mask and depth.

**Labels.** Object ``i`` obstructs object ``j`` -- edge ``(i, j)`` -- when at least
``min_occlusion_pixels`` pixels are visible as ``i`` while lying inside ``j``'s amodal mask, with
``i`` nearer to the camera than ``j``'s own surface there by more than ``depth_tolerance_m``. The
per-pair pixel counts and mean depth gaps are kept, so that users can re-threshold. Both
directions are tested independently, so 2-cycles (interlocked objects) are labelled as such.

**Difficulty tags** (the three hard cases of the thesis's Section 3.2): the pairs in 2-cycles
and whether a longer cycle exists; for each edge, the fraction of the overlap of the two amodal
masks that a third object covers (an *occluded boundary* when positive; the thesis's pattern
``(c, a), (c, b)`` also flagged); and *small overlaps*, edges whose pixel count is below
``small_overlap_pixels`` or below ``small_overlap_fraction`` of the obstructed object's area.

**Physical label** (optional, ``physical=True``): each object ``j`` is lifted by ``lift_m`` in
the simulation; the objects that move by more than ``move_tolerance_m`` must be cleared before
``j`` is picked, giving the edges ``(i, j)`` of ``physical_edges``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from ...simulator import pybullet as pb
import pybullet_data

from ...arguments import integer, number
from ...graphs import ObstructionGraph
from .objects import KIND_WEIGHTS, KINDS, add_object

FAMILIES = ("bin", "table")
NEAR, FAR = 0.05, 3.0
HIDDEN = np.array([0.0, 0.0, -50.0])  # where bodies wait while another object is rendered alone


@dataclass(frozen=True)
class SceneConfig:
    """Everything that defines how a scene is made (the data sets key their caches on it).

    Pixel thresholds are given for a 256 x 256 image and scale with the image area.
    """

    family: str = "bin"
    image_size: int = 256
    min_objects: int = 3  # when n_objects is None, a uniform count in [min_objects, max_objects]
    max_objects: int = 15
    min_visible_pixels: int = 30  # a vertex must show at least this many pixels
    depth_tolerance_m: float = 0.004  # the occluder must be nearer by more than this
    min_occlusion_pixels: int = 12  # an edge needs at least this many occluding pixels
    small_overlap_pixels: int = 60  # below this an edge is a "small overlap"
    small_overlap_fraction: float = 0.03  # ... or below this fraction of the obstructed object
    settle_steps: int = 720  # 3 s at PyBullet's 240 Hz
    physical: bool = False  # also compute the lift label
    lift_m: float = 0.08
    move_tolerance_m: float = 0.01

    def __post_init__(self):
        if self.family not in FAMILIES:
            raise ValueError(f"family must be one of {', '.join(FAMILIES)}; got {self.family!r}")
        integer("image_size", self.image_size, low=64, unit="pixels")
        for name in ("min_objects", "max_objects", "min_visible_pixels", "min_occlusion_pixels",
                     "small_overlap_pixels", "settle_steps"):
            integer(name, getattr(self, name), low=0)
        if self.min_objects > self.max_objects:
            raise ValueError(f"min_objects ({self.min_objects}) must not exceed max_objects ({self.max_objects})")
        for name in ("depth_tolerance_m", "small_overlap_fraction", "lift_m", "move_tolerance_m"):
            number(name, getattr(self, name), low=0)

    def pixels(self, count_at_256: int) -> int:
        """A pixel threshold given at 256 x 256, scaled to this image size."""
        return max(1, int(round(count_at_256 * (self.image_size / 256) ** 2)))


@dataclass
class Scene:
    seed: int
    family: str
    rgb: np.ndarray  # (H, W, 3) uint8
    depth: np.ndarray  # (H, W) float32, metres along the optical axis
    visible_masks: np.ndarray  # (N, H, W) bool
    amodal_masks: np.ndarray  # (N, H, W) bool
    amodal_depth: np.ndarray  # (N, H, W) float32, each object's depth rendered alone (inf outside it)
    boxes: np.ndarray  # (N, 4) float32 x1, y1, x2, y2 of the visible masks
    amodal_boxes: np.ndarray  # (N, 4) float32
    edges: np.ndarray  # (E, 2) int64, (tail, head): tail obstructs head
    occlusion_pixels: np.ndarray  # (N, N) int64: pixels of i in front of j
    depth_gap: np.ndarray  # (N, N) float32: mean depth gap over those pixels (0 where none)
    kinds: list[str]
    tags: dict[str, Any]
    camera: dict[str, Any]
    physical_edges: np.ndarray | None = None
    config: dict[str, Any] = field(default_factory=dict)

    @property
    def n(self) -> int:
        return len(self.boxes)

    @property
    def segmentation(self) -> np.ndarray:
        """(H, W) int64: the index of the vertex seen at each pixel, -1 for tray, ground or background."""
        seg = np.full(self.depth.shape, -1, dtype=np.int64)
        for k, mask in enumerate(self.visible_masks):
            seg[mask] = k
        return seg

    @property
    def graph(self) -> ObstructionGraph:
        return ObstructionGraph(self.n, self.edges)


# --------------------------------------------------------------------------- rendering


def _camera(rng: np.random.Generator, family: str) -> dict[str, Any]:
    """A camera pose with small random variations (documented ranges)."""
    if family == "bin":  # top-down over the tray
        eye = [rng.uniform(-0.02, 0.02), rng.uniform(-0.02, 0.02), rng.uniform(0.90, 0.98)]
        target = [rng.uniform(-0.01, 0.01), rng.uniform(-0.01, 0.01), 0.0]
        yaw = rng.uniform(-np.pi / 18, np.pi / 18)
        up = [np.sin(yaw), np.cos(yaw), 0.0]
        fov = rng.uniform(40.0, 44.0)
    else:  # oblique over a table top
        elevation = np.radians(rng.uniform(45.0, 65.0))
        azimuth = rng.uniform(0, 2 * np.pi)
        dist = rng.uniform(0.75, 0.9)
        target = [0.0, 0.0, 0.02]
        eye = [dist * np.cos(elevation) * np.cos(azimuth), dist * np.cos(elevation) * np.sin(azimuth),
               0.02 + dist * np.sin(elevation)]
        up = [0.0, 0.0, 1.0]
        fov = rng.uniform(40.0, 46.0)
    light = rng.normal(size=3)
    light[2] = abs(light[2]) + 1.0
    return {"eye": [float(v) for v in eye], "target": [float(v) for v in target], "up": [float(v) for v in up],
            "fov_deg": float(fov), "light_direction": [float(v) for v in light / np.linalg.norm(light)],
            "light_color": [float(v) for v in rng.uniform(0.85, 1.0, 3)],
            "ambient": float(rng.uniform(0.5, 0.7)), "diffuse": float(rng.uniform(0.4, 0.6)),
            "specular": float(rng.uniform(0.05, 0.3))}


def render_view(client: int, camera: dict, size: int, lit: bool = True):
    """``(rgb, depth, segmentation)`` of the scene in ``client`` seen by ``camera`` at ``size`` pixels
    (``lit=False``: unlit and without the segmentation, ``None``: the depth of one object alone)."""
    view = pb.computeViewMatrix(camera["eye"], camera["target"], camera["up"], physicsClientId=client)
    proj = pb.computeProjectionMatrixFOV(camera["fov_deg"], 1.0, NEAR, FAR, physicsClientId=client)
    kwargs = dict(renderer=pb.ER_TINY_RENDERER, physicsClientId=client)
    if lit:
        kwargs.update(lightDirection=camera["light_direction"], lightColor=camera["light_color"],
                      lightAmbientCoeff=camera["ambient"], lightDiffuseCoeff=camera["diffuse"],
                      lightSpecularCoeff=camera["specular"], shadow=1)
    else:
        kwargs.update(flags=pb.ER_NO_SEGMENTATION_MASK)
    _, _, rgb, buffer, seg = pb.getCameraImage(size, size, view, proj, **kwargs)
    buffer = np.asarray(buffer, dtype=np.float64).reshape(size, size)
    depth = (FAR * NEAR / (FAR - (FAR - NEAR) * buffer)).astype(np.float32)
    depth[buffer >= 1.0 - 1e-7] = np.inf
    rgb = np.asarray(rgb, dtype=np.uint8).reshape(size, size, 4)[..., :3].copy()
    seg = None if seg is None or not lit else np.asarray(seg, dtype=np.int64).reshape(size, size)
    return rgb, depth, seg


def mask_boxes(masks: np.ndarray) -> np.ndarray:
    """Tight boxes of masks in continuous pixel coordinates (pixel k spans [k, k + 1))."""
    out = np.zeros((len(masks), 4), dtype=np.float32)
    for k, m in enumerate(masks):
        rows, cols = np.flatnonzero(m.any(1)), np.flatnonzero(m.any(0))
        if len(rows):
            out[k] = (cols[0], rows[0], cols[-1] + 1, rows[-1] + 1)
    return out


def render_and_label(client: int, bodies: list[int], camera: dict, config: SceneConfig,
                     kinds: list[str] | None = None, seed: int = -1) -> tuple[Scene, list[int]]:
    """Render the bodies of a prepared simulation and label their obstructions.

    ``bodies`` are the candidate objects (the tray and the ground are not in it); those with fewer
    than ``min_visible_pixels`` visible pixels are dropped. Returns the scene and the body ids of
    its vertices, in order. Used by :func:`simulate_scene` and by scenes built by hand.
    """
    size = config.image_size
    rgb, depth, seg = render_view(client, camera, size)
    visible = np.stack([seg == b for b in bodies]) if bodies else np.zeros((0, size, size), bool)
    keep = [k for k in range(len(bodies)) if visible[k].sum() >= config.pixels(config.min_visible_pixels)]
    bodies = [bodies[k] for k in keep]
    kinds = [kinds[k] for k in keep] if kinds is not None else ["body"] * len(bodies)
    visible = visible[keep]

    # every other body (and the ground) out of view while one object is rendered alone
    everything = [pb.getBodyUniqueId(k, physicsClientId=client) for k in range(pb.getNumBodies(physicsClientId=client))]
    poses = {b: pb.getBasePositionAndOrientation(b, physicsClientId=client) for b in everything}
    for k, b in enumerate(everything):
        pb.resetBasePositionAndOrientation(b, (HIDDEN + [3.0 * k, 0, 0]).tolist(), [0, 0, 0, 1], physicsClientId=client)
    amodal_depth = np.full((len(bodies), size, size), np.inf, dtype=np.float32)
    for k, b in enumerate(bodies):
        pb.resetBasePositionAndOrientation(b, *poses[b], physicsClientId=client)
        amodal_depth[k] = render_view(client, camera, size, lit=False)[1]
        pb.resetBasePositionAndOrientation(b, (HIDDEN + [3.0 * everything.index(b), 0, 0]).tolist(), [0, 0, 0, 1],
                                           physicsClientId=client)
    for b, (pos, orn) in poses.items():
        pb.resetBasePositionAndOrientation(b, pos, orn, physicsClientId=client)
    amodal = np.isfinite(amodal_depth)
    visible &= amodal  # a visible pixel of an object is always inside its own silhouette

    n = len(bodies)
    counts = np.zeros((n, n), dtype=np.int64)
    gaps = np.zeros((n, n), dtype=np.float32)
    for i in range(n):
        for j in range(n):
            if i == j:
                continue
            region = visible[i] & amodal[j]
            if not region.any():
                continue
            gap = amodal_depth[j][region] - depth[region]
            front = gap > config.depth_tolerance_m
            counts[i, j] = int(front.sum())
            gaps[i, j] = float(gap[front].mean()) if front.any() else 0.0
    edges = np.argwhere(counts >= config.pixels(config.min_occlusion_pixels)).astype(np.int64).reshape(-1, 2)
    tags = difficulty_tags(edges, counts, visible, amodal, config)
    return Scene(seed=seed, family=config.family, rgb=rgb, depth=depth, visible_masks=visible, amodal_masks=amodal,
                 amodal_depth=amodal_depth, boxes=mask_boxes(visible), amodal_boxes=mask_boxes(amodal), edges=edges,
                 occlusion_pixels=counts, depth_gap=gaps, kinds=kinds, tags=tags, camera=camera,
                 config=asdict(config), physical_edges=None), bodies


def difficulty_tags(edges: np.ndarray, counts: np.ndarray, visible: np.ndarray, amodal: np.ndarray,
                    config: SceneConfig) -> dict[str, Any]:
    """The three hard cases of Section 3.2 for one labelled scene (see the module's doc)."""
    n = len(visible)
    graph = ObstructionGraph(n, edges)
    edge_set = set(map(tuple, edges.tolist()))
    two_cycle_pairs = graph.two_cycles()
    cycles = graph.cycles()
    covered, thesis_pattern, small = [], [], []
    for i, j in edges.tolist():
        overlap = amodal[i] & amodal[j]
        others = np.zeros_like(overlap)
        for k in range(n):
            if k not in (i, j):
                others |= visible[k]
        area = overlap.sum()
        covered.append(float((overlap & others).sum() / area) if area else 0.0)
        thesis_pattern.append(any((k, i) in edge_set and (k, j) in edge_set for k in range(n) if k not in (i, j)))
        small.append(bool(counts[i, j] < config.pixels(config.small_overlap_pixels)
                          or counts[i, j] < config.small_overlap_fraction * amodal[j].sum()))
    in_two_cycle = [bool((j, i) in edge_set) for i, j in edges.tolist()]
    return {
        "two_cycle_pairs": [list(p) for p in two_cycle_pairs],
        "edge_in_two_cycle": in_two_cycle,
        "longest_cycle": max((len(c) for c in cycles), default=0),
        "has_longer_cycle": any(len(c) >= 3 for c in cycles),
        "edge_on_cycle": graph.edges_in_cycles().tolist(),
        "occluded_boundary_fraction": covered,
        "occluded_boundary_thesis_pattern": thesis_pattern,
        "small_overlap": small,
    }


# --------------------------------------------------------------------------- simulation


def new_client(family: str) -> tuple[int, list[int]]:
    """A fresh DIRECT client with gravity, the ground and (for bins) the tray."""
    client = pb.connect(pb.DIRECT)
    pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=client)
    pb.setGravity(0, 0, -9.81, physicsClientId=client)
    fixed = [pb.loadURDF("plane.urdf", physicsClientId=client)]
    if family == "bin":
        fixed.append(pb.loadURDF("tray/traybox.urdf", [0, 0, 0], physicsClientId=client))
    return client, fixed


def _inside(client: int, body: int, family: str) -> bool:
    pos, _ = pb.getBasePositionAndOrientation(body, physicsClientId=client)
    limit = 0.28 if family == "bin" else 0.45
    return abs(pos[0]) < limit and abs(pos[1]) < limit and pos[2] > -0.02


def raise_body(client: int, body: int, lift_m: float, steps: int = 120, max_force: float = 20.0) -> float:
    """The gripper of the lift label: ``body`` held by a fixed constraint that rises by ``lift_m``
    over the first 3/4 of ``steps`` at most ``max_force`` newtons, then let go. Returns how far
    the body rose (it stays short of ``lift_m`` when something pins it down)."""
    pos, orn = pb.getBasePositionAndOrientation(body, physicsClientId=client)
    cid = pb.createConstraint(body, -1, -1, -1, pb.JOINT_FIXED, [0, 0, 0], [0, 0, 0], pos, childFrameOrientation=orn,
                              physicsClientId=client)
    for s in range(steps):
        target = [pos[0], pos[1], pos[2] + lift_m * min(1.0, (s + 1) / (0.75 * steps))]
        pb.changeConstraint(cid, target, orn, maxForce=max_force, physicsClientId=client)
        pb.stepSimulation(physicsClientId=client)
    risen = pb.getBasePositionAndOrientation(body, physicsClientId=client)[0][2] - pos[2]
    pb.removeConstraint(cid, physicsClientId=client)
    return float(risen)


def positions(client: int, bodies: list[int]) -> np.ndarray:
    """``(len(bodies), 3)`` base positions in metres."""
    return np.array([pb.getBasePositionAndOrientation(b, physicsClientId=client)[0] for b in bodies]).reshape(-1, 3)


def lift_label(client: int, bodies: list[int], config: SceneConfig, steps: int = 120) -> np.ndarray:
    """Edges ``(i, j)``: lifting ``j`` by ``lift_m`` moves ``i`` by more than ``move_tolerance_m``."""
    edges = []
    for j, body in enumerate(bodies):
        state = pb.saveState(physicsClientId=client)
        before = positions(client, bodies)
        raise_body(client, body, config.lift_m, steps)
        after = positions(client, bodies)
        pb.restoreState(stateId=state, physicsClientId=client)
        pb.removeState(state, physicsClientId=client)
        moved = np.linalg.norm(after - before, axis=1) > config.move_tolerance_m
        edges += [(i, j) for i in np.flatnonzero(moved) if i != j]
    return np.asarray(edges, dtype=np.int64).reshape(-1, 2)


def _check_seed(seed, n_objects) -> None:
    integer("seed", seed, low=0)
    integer("n_objects", n_objects, low=0, high=60, optional=True)


def build_scene(seed: int, n_objects: int | None, config: SceneConfig) -> tuple[int, list[int], list[str], dict]:
    """The settled simulation of scene ``seed``, left running: ``(client, bodies, kinds, camera)``,
    the bodies that stayed in the tray or on the table. The caller disconnects the client. The
    same arguments give the same simulation, so a scene can be built again to act in it (the
    picking notebook) after :func:`simulate_scene` labelled it."""
    _check_seed(seed, n_objects)
    rng = np.random.default_rng([int(seed), FAMILIES.index(config.family)])
    n = int(rng.integers(config.min_objects, config.max_objects + 1)) if n_objects is None else int(n_objects)
    client, _ = new_client(config.family)
    try:
        spread = 0.10 if config.family == "bin" else 0.18
        bodies, kinds = [], []
        for k in range(n):
            kind = str(rng.choice(KINDS, p=KIND_WEIGHTS))
            position = [rng.uniform(-spread, spread), rng.uniform(-spread, spread), 0.12 + 0.045 * k]
            orientation = pb.getQuaternionFromEuler(rng.uniform(0, 2 * np.pi, 3).tolist())
            colour = [*rng.uniform(0.1, 1.0, 3).tolist(), 1.0]
            bodies.append(add_object(client, kind, rng, position, orientation, rng.uniform(0.8, 1.25), colour))
            kinds.append(kind)
        for _ in range(config.settle_steps):
            pb.stepSimulation(physicsClientId=client)
        inside = [k for k, b in enumerate(bodies) if _inside(client, b, config.family)]
        for k, b in enumerate(bodies):
            if k not in inside:
                pb.removeBody(b, physicsClientId=client)
        bodies, kinds = [bodies[k] for k in inside], [kinds[k] for k in inside]
        return client, bodies, kinds, _camera(rng, config.family)
    except BaseException:
        pb.disconnect(physicsClientId=client)
        raise


def simulate_scene(seed: int, n_objects: int | None = None, family: str = "bin", image_size: int = 256,
                   config: SceneConfig | None = None) -> Scene:
    """Drop objects, let them settle, render and label one scene; the same seed gives the same
    scene byte for byte. ``config`` overrides ``family`` and ``image_size`` when given."""
    config = config or SceneConfig(family=family, image_size=image_size)
    client, bodies, kinds, camera = build_scene(seed, n_objects, config)
    try:
        scene, kept = render_and_label(client, bodies, camera, config, kinds, seed=int(seed))
        if config.physical:
            scene.physical_edges = lift_label(client, kept, config)
        return scene
    finally:
        pb.disconnect(physicsClientId=client)
