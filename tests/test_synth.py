"""The synthetic traffic generator: determinism, density, safety, camera, visibility, export."""

from __future__ import annotations

import ast
from functools import cache
from pathlib import Path

import cv2
import numpy as np
import pytest
from scipy.spatial import cKDTree

from roadtrack.datasets.mot import load_sequence
from roadtrack.datasets.motfiles import read_gt
from roadtrack.datasets.registry import get_dataset
from roadtrack.datasets.synth import PRESET_NAMES, PRESETS, SceneSpec, generate, make_scene, preset
from roadtrack.datasets.synth.agents import (
    CAR,
    PEDESTRIAN,
    TWO_WHEELER,
    TYPE_IDS,
    TYPES,
    sample_bodies,
)
from roadtrack.datasets.synth.camera import build_camera
from roadtrack.datasets.synth.export import export
from roadtrack.datasets.synth.generate import RULES, SynthScene
from roadtrack.datasets.synth.layout import LANE_WIDTH, build_layout
from roadtrack.datasets.synth.state import CROSS, DWELL, WALK, Agents
from roadtrack.datasets.synth.vehicles import (
    JAM_GAP,
    MAX_BRAKE,
    S_MIN,
    VehicleIndex,
    idm,
    step_vehicles,
)
from roadtrack.datasets.synth.visibility import frame_visibility
from roadtrack.trackers.agents import AgentType

SYNTH_DIR = Path(__file__).resolve().parents[1] / "datasets" / "synth"
# Presets are generated once per test session; the two largest with fewer frames.
TEST_FRAMES = {"jam-1000": 60, "extreme-3000": 40}


@cache
def scene(name: str) -> SynthScene:
    return generate(name, frames=TEST_FRAMES.get(name))


def vehicle_rows(s: SynthScene, frame: int) -> np.ndarray:
    t = s.tracks
    return np.flatnonzero((t.frame == frame) & (t.type != PEDESTRIAN))


def gt_with_tracks(s: SynthScene) -> np.ndarray:
    """Row of s.tracks for every gt row (same frame and id)."""
    t = s.tracks
    key_t = t.frame * 10**7 + t.id
    key_g = s.gt.frame * 10**7 + s.gt.id
    order = np.argsort(key_t)
    rows = order[np.searchsorted(key_t[order], key_g)]
    assert np.array_equal(key_t[rows], key_g)
    return rows


# ----------------------------------------------------------------------------- determinism


def test_same_seed_same_arrays_other_seed_differs() -> None:
    a = make_scene(40, frames=30, seed=5, view="front")
    b = make_scene(40, frames=30, seed=5, view="front")
    for name in ("frame", "id", "xywh", "conf", "cls", "vis"):
        x, y = getattr(a.gt, name), getattr(b.gt, name)
        assert x.dtype == y.dtype and np.array_equal(x, y), name
    for name in a.tracks.__dataclass_fields__:
        assert np.array_equal(getattr(a.tracks, name), getattr(b.tracks, name),
                              equal_nan=True), name
    c = make_scene(40, frames=30, seed=6, view="front")
    assert len(c.gt) != len(a.gt) or not np.array_equal(c.gt.xywh, a.gt.xywh)


def test_agent_types_are_the_trackers() -> None:
    for type_id in TYPE_IDS:
        assert AgentType(type_id).name.lower() == {
            1: "pedestrian", 2: "bicycle", 3: "two_wheeler", 4: "three_wheeler", 5: "car",
            6: "bus_truck"}[type_id]


def test_no_import_of_harness_or_trackers() -> None:
    for path in SYNTH_DIR.glob("*.py"):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                module = ("." * node.level) + (node.module or "")
                assert "harness" not in module and "trackers" not in module, (path, module)
            if isinstance(node, ast.Import):
                for alias in node.names:
                    assert "harness" not in alias.name and "trackers" not in alias.name, path


# ----------------------------------------------------------------------------- density


@pytest.mark.parametrize("name", PRESET_NAMES)
def test_agents_per_frame_near_target(name: str) -> None:
    s = scene(name)
    per_frame = np.bincount(s.gt.frame, minlength=s.info.length + 1)[1:]
    target = PRESETS[name].agents
    assert abs(per_frame.mean() - target) <= 0.15 * target, per_frame.mean()
    assert (np.abs(per_frame - target) <= 0.25 * target + 2).all()
    assert s.info.length == len(per_frame) and s.info.fps == 30
    # agents enter and leave the view
    first = np.full(s.gt.id.max() + 1, np.iinfo(np.int64).max)
    np.minimum.at(first, s.gt.id, s.gt.frame)
    last = np.zeros(s.gt.id.max() + 1, np.int64)
    np.maximum.at(last, s.gt.id, s.gt.frame)
    seen = np.unique(s.gt.id)
    assert (first[seen] > 1).any() and (last[seen] < s.info.length).any()


def test_make_scene_any_density() -> None:
    s = make_scene(60, frames=40, seed=2, view="top")
    per_frame = np.bincount(s.gt.frame)[1:]
    assert abs(per_frame.mean() - 60) <= 9
    assert s.spec.view == "top" and s.name == "synth-top-60-seed2"


@pytest.mark.parametrize("name", ["dense-100", "crowd-300"])
def test_every_type_in_dense_presets(name: str) -> None:
    present = set(np.unique(scene(name).gt.cls).tolist())
    assert present == set(TYPE_IDS)


# ----------------------------------------------------------------------------- safety


@pytest.mark.parametrize("name", ["dense-100", "crowd-300", "jam-1000", "extreme-3000"])
def test_vehicles_never_overlap_and_keep_min_gap(name: str) -> None:
    s = scene(name)
    t = s.tracks
    y = s.layout.street_y[t.street] + t.lat
    checked = 0
    for frame in range(1, s.info.length + 1):
        rows = vehicle_rows(s, frame)
        pairs = cKDTree(np.column_stack([t.s[rows], y[rows]])).query_pairs(
            16.0, output_type="ndarray")
        if not len(pairs):
            continue
        i, j = rows[pairs[:, 0]], rows[pairs[:, 1]]
        gap_s = np.abs(t.s[i] - t.s[j]) - (t.length[i] + t.length[j]) / 2
        gap_l = np.abs(y[i] - y[j]) - (t.width[i] + t.width[j]) / 2
        assert (np.maximum(gap_s, gap_l) > -1e-6).all(), "two vehicles overlap"
        # Follower and leader in one corridor (laterally overlapping): IDM's minimum gap.
        same = (gap_l < 0) & (t.street[i] == t.street[j]) & (t.dir[i] == t.dir[j])
        assert (gap_s[same] >= S_MIN - 1e-6).all(), gap_s[same].min()
        checked += int(same.sum())
    assert checked > 0


def test_idm_follower_stops_behind_a_stopped_vehicle() -> None:
    spec = SceneSpec("idm", 10, 10, "top", vehicle_gap=30.0)
    rng = np.random.default_rng(0)
    layout = build_layout(spec, rng)
    types = np.array([CAR, CAR])
    lane = LANE_WIDTH / 2
    V = Agents.new(np.array([1, 2]), types, np.zeros(2, np.int64), np.ones(2),
                   np.array([layout.s_start + 150.0, layout.s_start + 10.0]), np.full(2, lane),
                   np.array([0.0, 12.0]), np.full(2, 4.5), np.full(2, 1.8), np.full(2, 1.5),
                   np.array([12.0, 12.0]))
    V.mode[0] = DWELL  # the leader stands still
    gaps, speeds = [], []
    for _ in range(30 * 40):
        step_vehicles(V, Agents.empty(), VehicleIndex(V, layout.street_y),
                      np.zeros((0, 6), np.int64), layout, spec.dt, rng)
        gaps.append(V.s[0] - V.s[1] - 4.5)
        speeds.append(V.speed[1])
    gaps, speeds = np.array(gaps), np.array(speeds)
    decel = -np.diff(speeds) * spec.fps
    assert gaps.min() >= S_MIN - 1e-9
    assert speeds[-1] < 0.05 and gaps[-1] <= JAM_GAP[CAR] + 0.5  # stopped about s0 behind
    assert decel.max() <= MAX_BRAKE + 1e-9
    assert np.abs(V.lat - lane).max() < 1e-9  # a single car never wanders out of its lane


def test_idm_terms() -> None:
    car = np.array([CAR])
    free = idm(np.array([0.0]), np.array([10.0]), car, np.array([np.inf]), np.array([0.0]))
    assert free[0] == pytest.approx(TYPES[CAR].accel)
    at_v0 = idm(np.array([10.0]), np.array([10.0]), car, np.array([np.inf]), np.array([0.0]))
    assert at_v0[0] == pytest.approx(0.0)
    close = idm(np.array([10.0]), np.array([12.0]), car, np.array([5.0]), np.array([10.0]))
    assert close[0] < -TYPES[CAR].decel  # closer than the safe gap: brake hard


def test_lane_changes_and_filtering_happen() -> None:
    s = scene("dense-100")
    t = s.tracks
    cars = t.type == CAR
    lanes = s.layout.lane_of(t.lat)
    changed = [len(np.unique(lanes[cars & (t.id == i)])) > 1 for i in np.unique(t.id[cars])]
    assert any(changed), "no car ever changed lanes"
    # Two-wheelers ride anywhere across their lane, cars near its centre.
    offset = np.abs(np.abs(t.lat) % LANE_WIDTH - LANE_WIDTH / 2)
    assert np.median(offset[t.type == TWO_WHEELER]) > 2 * np.median(offset[cars])
    # ... and beside cars in the same lane (filtering).
    beside = 0
    for frame in range(1, s.info.length + 1, 10):
        rows = vehicle_rows(s, frame)
        tw, car = rows[t.type[rows] == TWO_WHEELER], rows[t.type[rows] == CAR]
        same_lane = (lanes[tw][:, None] == lanes[car][None]) & (
            t.dir[tw][:, None] == t.dir[car][None])
        along = np.abs(t.s[tw][:, None] - t.s[car][None]) < 3.0
        beside += int((same_lane & along).sum())
    assert beside > 0


def test_pedestrians_walk_on_sidewalks_cross_and_board() -> None:
    s = scene("dense-100")
    t = s.tracks
    ped = t.type == PEDESTRIAN
    walking = ped & (t.mode == WALK)
    assert (np.abs(t.lat[walking]) >= s.layout.half_road).all()
    crossing = ped & (t.mode == CROSS)
    # Out on the road among the vehicles, not just at the curb ...
    assert (np.abs(t.lat[crossing]) < s.layout.half_road - LANE_WIDTH).sum() > 0
    # ... moving across it (a wide road takes longer to cross than a clip lasts) ...
    c = scene("crowd-300").tracks
    crossing_c = (c.type == PEDESTRIAN) & (c.mode == CROSS)
    progress = [np.ptp(c.lat[crossing_c & (c.id == i)]) for i in np.unique(c.id[crossing_c])]
    assert sum(p > 2 * LANE_WIDTH for p in progress) >= 3
    # ... and some reach the far sidewalk, where they walk on.
    finished = 0
    for name in ("sparse-10", "dense-100", "crowd-300"):
        u = scene(name).tracks
        for i in np.unique(u.id[(u.type == PEDESTRIAN) & (u.mode == CROSS)]):
            modes = u.mode[u.id == i]
            finished += int((modes[np.argmax(modes == CROSS):] == WALK).any())
    assert finished >= 3
    boarded = np.vstack([scene(n).boardings for n in ("dense-100", "crowd-300")])
    assert len(boarded) >= 1
    for name in ("dense-100", "crowd-300"):
        c = scene(name)
        for frame, person, vehicle in c.boardings:
            tc = c.tracks
            assert tc.frame[tc.id == person].max() == frame - 1  # the track ends there
            row = np.flatnonzero((tc.id == vehicle) & (tc.frame == frame - 1))
            assert tc.mode[row[0]] == DWELL  # at a stopped vehicle
            last = np.flatnonzero((tc.id == person) & (tc.frame == frame - 1))[0]
            assert abs(tc.s[last] - tc.s[row[0]]) < tc.length[row[0]] / 2 + 1.0


# ----------------------------------------------------------------------------- camera


def test_front_view_far_boxes_are_smaller() -> None:
    spec = preset("dense-100")
    layout = build_layout(spec, np.random.default_rng(0))
    camera = build_camera(spec, layout)
    s = np.array([20.0, 40.0, 80.0]) + layout.s_start
    ones = np.ones(3)
    xywh, depth = camera.project(s, 2.0 * ones, 4.5 * ones, 1.8 * ones, 1.5 * ones)
    assert (np.diff(xywh[:, 3]) < 0).all() and (np.diff(xywh[:, 2]) < 0).all()
    assert (np.diff(depth) > 0).all()
    ratio = xywh[0, 3] / xywh[2, 3]
    assert 0.6 * (depth[2] / depth[0]) < ratio < 1.4 * (depth[2] / depth[0])
    # In the data: fully visible cars shrink with distance.
    sc = scene("dense-100")
    rows = gt_with_tracks(sc)
    car = (sc.gt.cls == CAR) & (sc.gt.vis > 0.99)
    dist = sc.tracks.s[rows][car]
    height = sc.gt.xywh[car, 3]
    rank = np.corrcoef(np.argsort(np.argsort(dist)), np.argsort(np.argsort(height)))[0, 1]
    assert rank < -0.9


def test_top_view_is_orthographic() -> None:
    sc = scene("crowd-300")
    rows = gt_with_tracks(sc)
    inner = sc.gt.vis == 1.0
    length_px = sc.gt.xywh[inner, 2] / sc.tracks.length[rows][inner]
    assert np.allclose(length_px, sc.camera.scale, rtol=0.01)


def test_boxes_inside_image_and_clipped_consistently() -> None:
    for name in ("dense-100", "crowd-300"):
        sc = scene(name)
        x, y, w, h = sc.gt.xywh.T
        assert (x >= 0).all() and (y >= 0).all() and (w >= 1).all() and (h >= 1).all()
        assert (x + w <= sc.info.width + 1e-6).all() and (y + h <= sc.info.height + 1e-6).all()
        full = sc.tracks.xywh[gt_with_tracks(sc)]
        cut = ((full[:, 0] < -0.5) | (full[:, 1] < -0.5)
               | (full[:, 0] + full[:, 2] > sc.info.width + 0.5)
               | (full[:, 1] + full[:, 3] > sc.info.height + 0.5))
        inside_share = w * h / (full[:, 2] * full[:, 3])
        assert cut.any()
        assert (sc.gt.vis[cut] <= inside_share[cut] + 0.05).all()


# ----------------------------------------------------------------------------- visibility


def test_visibility_of_two_boxes() -> None:
    boxes = np.array([[100.0, 100.0, 50.0, 100.0], [125.0, 100.0, 50.0, 100.0]])
    vis = frame_visibility(boxes, np.array([20.0, 10.0]), 640, 480)  # the second is nearer
    assert vis == pytest.approx([0.5, 1.0])
    vis = frame_visibility(boxes, np.array([10.0, 20.0]), 640, 480)
    assert vis == pytest.approx([1.0, 0.5])
    # Two occluders covering the same half count once (a union, not a sum).
    three = np.vstack([boxes, boxes[1]])
    vis = frame_visibility(three, np.array([30.0, 10.0, 20.0]), 640, 480)
    assert vis[0] == pytest.approx(0.5)
    # The border hides too.
    assert frame_visibility(np.array([[-25.0, 0, 50, 50]]), np.zeros(1), 640, 480)[0] == 0.5


def test_visibility_matches_nearer_overlapping_boxes() -> None:
    sc = scene("dense-100")
    rows = gt_with_tracks(sc)
    full, depth = sc.tracks.xywh[rows], sc.tracks.depth[rows]
    offsets = np.searchsorted(sc.gt.frame, np.arange(sc.info.length + 2))
    occluded = 0
    for frame in range(1, sc.info.length + 1, 7):
        a, b = offsets[frame], offsets[frame + 1]
        box, d, vis = full[a:b], depth[a:b], sc.gt.vis[a:b]
        x0, y0 = box[:, 0], box[:, 1]
        x1, y1 = x0 + box[:, 2], y0 + box[:, 3]
        iw = np.clip(np.minimum(x1[:, None], x1) - np.maximum(x0[:, None], x0), 0, None)
        ih = np.clip(np.minimum(y1[:, None], y1) - np.maximum(y0[:, None], y0), 0, None)
        share = iw * ih / (box[:, 2] * box[:, 3])[:, None]  # [i, j]: of i covered by j
        nearer = d[None, :] < d[:, None]
        share = np.where(nearer, share, 0.0)
        tol = 0.05 + 4 * (box[:, 2] + box[:, 3]) / (box[:, 2] * box[:, 3])  # pixel rounding
        assert (vis <= 1 - share.max(axis=1) + tol).all()
        hit = share.max(axis=1) > 0.3
        occluded += int(hit.sum())
        assert (vis[hit] < 1.0).all()
    assert occluded > 0
    hidden = sc.gt.vis < sc.spec.min_visibility
    assert hidden.any() and (sc.gt.conf[hidden] == 0).all() and (sc.gt.conf[~hidden] == 1).all()


# ----------------------------------------------------------------------------- export, dataset


def test_export_reads_back_equal(tmp_path: Path) -> None:
    sc = generate("urban-30", frames=12)
    folder = export(sc, tmp_path, frames=True)
    assert folder == tmp_path / "SYNTH" / "train" / "urban-30"
    seq = load_sequence(folder, "TRAF", "train")
    for name in ("frame", "id", "xywh", "conf", "cls", "vis"):
        assert np.array_equal(getattr(seq.gt, name), getattr(sc.gt, name)), name
    assert (seq.info.length, seq.info.width, seq.info.height, seq.info.fps) == (12, 1280, 720, 30)
    assert not seq.info.inferred
    assert [p.name for p in seq.images] == [f"{k:06d}.jpg" for k in range(1, 13)]
    image = cv2.imread(str(seq.images[-1]))
    assert image.shape == (720, 1280, 3) and image.std() > 10
    assert np.array_equal(read_gt(folder / "gt" / "gt.txt").cls, sc.gt.cls)
    # The registered dataset prefers the export (and so finds its frames).
    loaded = get_dataset("synth").load(tmp_path, "urban-30")
    assert loaded.benchmark == "SYNTH" and len(loaded.images) == 12 and loaded.info.length == 12


def test_export_without_frames_by_name(tmp_path: Path) -> None:
    folder = export(make_scene(20, frames=5, seed=1).spec, tmp_path)
    assert (folder / "gt" / "gt.txt").is_file() and not (folder / "img1").exists()
    assert "synth-front-20-seed1" in get_dataset("synth").sequences(tmp_path)


def test_registered_dataset(tmp_path: Path) -> None:
    synth = get_dataset("synth")
    assert synth.available(tmp_path) and synth.available(tmp_path / "missing")
    assert getattr(synth, "needs_data_root", False) is False
    assert synth.load(tmp_path / "missing", "sparse-10").has_gt  # no data root at all
    assert synth.sequences(tmp_path) == list(PRESET_NAMES)
    assert synth.sequences(tmp_path, "test") == []
    assert "\n" not in synth.describe() and "SYNTH" in synth.describe()
    seq = synth.load(tmp_path, "sparse-10")
    again = synth.load(tmp_path, "sparse-10")
    assert seq.gt is again.gt  # generated once per process
    assert seq.benchmark == "SYNTH" and seq.rules == RULES and not seq.rules.uses_classes
    assert seq.folder is None and seq.images == [] and seq.has_gt and not seq.server_only
    with pytest.raises(ValueError):
        seq.gt.xywh[0, 0] = 1.0  # read-only: no caller can spoil the cache
    other = synth.load(tmp_path, "sparse-10-seed4")
    assert other.name == "sparse-10-seed4" and not np.array_equal(other.gt.xywh[:5],
                                                                  seq.gt.xywh[:5])
    from roadtrack.datasets.textio import DataError

    with pytest.raises(DataError, match="no such synth sequence"):
        synth.load(tmp_path, "nope")


def test_gt_noise_detects_a_synth_sequence(tmp_path: Path) -> None:
    from roadtrack.harness.detection.gtnoise import GTNoise

    seq = get_dataset("synth").load(tmp_path, "urban-30")
    dets = GTNoise(preset="clean").detect_sequence(seq)
    counted = seq.gt.conf != 0
    assert len(dets) == int(counted.sum())  # clean: every counted box, no false alarms
    assert dets.frame.min() >= 1 and dets.frame.max() <= seq.info.length
    noisy = GTNoise(preset="maskrcnn-like", seed=1).detect_sequence(seq)
    assert 0.5 * counted.sum() < len(noisy) < 1.2 * counted.sum()
    # the detections keep the scene's classes (its agent types, rickshaws included)
    kept = seq.gt.select(counted)
    assert np.array_equal(np.unique(dets.cls), np.unique(kept.cls)) and (dets.cls == 4).any()
    people = dets.cls == 1
    assert people.sum() == (kept.cls == 1).sum()


def test_spec_checks() -> None:
    with pytest.raises(ValueError, match="view"):
        SceneSpec("x", 10, 10, "side")
    with pytest.raises(ValueError, match="unknown synth preset"):
        preset("nope")
    with pytest.raises(ValueError):
        SceneSpec("x", 0, 10)
    lengths = sample_bodies(np.random.default_rng(0), np.full(1000, CAR))[0]
    assert 0.8 * TYPES[CAR].length <= lengths.min() and lengths.max() <= 1.2 * TYPES[CAR].length
