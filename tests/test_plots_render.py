"""Plots of a run and rendered tracks, on synthetic tables and images."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest

from roadtrack.datasets.boxes import Boxes
from roadtrack.harness.report.plots import (
    METRICS,
    fps_figure,
    metrics_figure,
    plot_scaling,
    scaling_figure,
    write_plots,
)
from roadtrack.harness.report.render import id_colour, render_tracks
from roadtrack.harness.runs.collect import TIMING_COLUMNS  # checked against the docs elsewhere
from roadtrack.harness.scoring.score import COLUMNS as SCORES


def _timing(experiment: str, dataset: str, variant: str, seq: str, agents: float, fps: float
            ) -> dict:
    row = dict.fromkeys(TIMING_COLUMNS, 1.0)
    row.update(experiment=experiment, dataset=dataset, split="train", variant=variant,
               motion=variant.split()[0], sequence=seq, agents_per_frame=agents, fps=fps)
    return row


@pytest.fixture
def timings() -> pd.DataFrame:
    rows = [_timing("traf", "traf", v, s, a, f)
            for v, k in (("constvel", 1.0), ("simcai phi=30", 0.5), ("simcai phi=60", 0.4))
            for s, a, f in (("TRAF29", 12.0, 3000.0 * k), ("TRAF30", 40.0, 900.0 * k))]
    rows.append(_timing("mot", "mot17", "constvel", "MOT17-02", 30.0, 1500.0))
    return pd.DataFrame(rows, columns=list(TIMING_COLUMNS))


def _score(experiment: str, variant: str, sequence: str, mota: float, idf1: float,
           hota: float) -> dict:
    row = dict.fromkeys(SCORES, 50.0)
    row.update(MOTA=mota, IDF1=idf1, HOTA=hota)
    return {"experiment": experiment, "label": experiment.upper(), "dataset": "traf",
            "split": "train", "variant": variant, "motion": variant.split()[0], "params": "{}",
            "detections": "gt-noise maskrcnn-like seed 0", "sequence": sequence, **row,
            "FPS": 100.0, "agents_per_frame": 10.0}


@pytest.fixture
def metrics() -> pd.DataFrame:
    return pd.DataFrame([
        _score("traf", "constvel", "TRAF29", 40.0, 50.0, 45.0),
        _score("traf", "constvel", "COMBINED", 41.5, 52.25, 46.0),
        _score("traf", "simcai", "COMBINED", 55.0, 61.0, 57.5),
        _score("dense", "constvel", "COMBINED", -23.0, 12.0, 20.0),
        _score("dense", "rvo", "COMBINED", 5.0, 30.0, 25.0),
    ])


# --- plots ------------------------------------------------------------------------------------


def test_write_plots_writes_decodable_pngs_sorted(metrics, timings, tmp_path) -> None:
    paths = write_plots(metrics, timings, tmp_path / "plots")
    names = [p.name for p in paths]
    assert names == ["fps_vs_agents.png", "metrics_dense.png", "metrics_traf.png"]
    for path in paths:
        image = cv2.imread(str(path))
        assert image is not None and image.shape[0] > 100 and image.shape[1] > 100
    # 7 x 4.8 inches at the fixed dpi of 100
    assert cv2.imread(str(paths[0])).shape[:2] == (480, 700)


def test_write_plots_is_byte_deterministic(metrics, timings, tmp_path) -> None:
    first = write_plots(metrics, timings, tmp_path / "a")
    second = write_plots(metrics, timings, tmp_path / "b")
    assert [p.read_bytes() for p in first] == [p.read_bytes() for p in second]
    assert all(b"Software" not in p.read_bytes() for p in first)


def test_write_plots_empty_inputs_write_nothing(tmp_path) -> None:
    folder = tmp_path / "plots"
    assert write_plots(pd.DataFrame(), pd.DataFrame(columns=list(TIMING_COLUMNS)),
                       folder) == []
    assert not folder.exists()


def test_test_split_without_scores_gets_no_bars(metrics, tmp_path) -> None:
    unscored = metrics.copy()
    unscored.loc[unscored["experiment"] == "dense", list(METRICS)] = np.nan
    names = [p.name for p in write_plots(unscored, pd.DataFrame(), tmp_path)]
    assert names == ["metrics_traf.png"]


def test_fps_figure_is_log_log_with_a_series_per_variant_and_marker_per_dataset(timings) -> None:
    ax = fps_figure(timings).axes[0]
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    assert "agents per frame" in ax.get_xlabel() and "frames/s" in ax.get_ylabel()
    assert ax.get_title()
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["constvel", "simcai phi=30", "simcai phi=60", "dataset traf",
                      "dataset mot17"]
    lines = ax.get_lines()
    points = sorted((float(x), float(y)) for line in lines for x, y in line.get_xydata())
    assert points == sorted(zip(timings["agents_per_frame"], timings["fps"], strict=True))
    constvel = [line for line in lines if line.get_color() == lines[0].get_color()]
    assert {line.get_marker() for line in constvel} == {"o", "s"}  # traf and mot17


def test_fps_figure_single_dataset_has_no_dataset_legend(timings) -> None:
    ax = fps_figure(timings[timings["dataset"] == "traf"]).axes[0]
    assert not any(t.get_text().startswith("dataset") for t in ax.get_legend().get_texts())


def test_metric_bars_have_the_metric_values(metrics) -> None:
    ax = metrics_figure(metrics, "traf").axes[0]
    heights = [p.get_height() for p in ax.patches]
    # grouped per metric (MOTA, IDF1, HOTA), one bar per variant (constvel, simcai)
    assert heights == pytest.approx([41.5, 55.0, 52.25, 61.0, 46.0, 57.5])
    assert ax.get_ylim() == (0.0, 100.0)
    assert [t.get_text() for t in ax.get_xticklabels()] == ["constvel", "simcai"]
    texts = {t.get_text() for t in ax.texts}
    assert {"41.5", "52.2", "61.0"} <= texts  # value labels (52.25 rounds half to even)


def test_negative_mota_extends_the_axis_down(metrics) -> None:
    ax = metrics_figure(metrics, "dense").axes[0]
    bottom, top = ax.get_ylim()
    assert bottom < -23.0 and top == 100.0
    assert min(p.get_height() for p in ax.patches) == pytest.approx(-23.0)


def _result(motion: str, agents: float, latency: float, **extra) -> dict:
    return {"motion": motion, "agents_per_frame": agents, "latency_ms": {"median": latency},
            "stages_ms": {"predict": latency / 4, "cost": latency / 2}, **extra}


def test_plot_scaling_log_log_with_reference_and_exponent(tmp_path) -> None:
    results = [_result("constvel", a, 0.01 * a, exponent=1.0) for a in (10.0, 100.0, 1000.0)]
    results += [_result("simcai", a, 0.02 * a ** 1.2) for a in (10.0, 100.0)]
    results.append({"motion": "rvo", "agents_per_frame": 50.0, "stages_ms": {"cost": 2.0}})
    fig = scaling_figure(results)
    ax = fig.axes[0]
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    assert "1.00" in ax.get_title()
    by_label = {line.get_label(): line for line in ax.get_lines()}
    assert set(by_label) == {"constvel", "simcai", "rvo", "slope 1 (linear)"}
    assert by_label["slope 1 (linear)"].get_linestyle() == "--"
    ref = by_label["slope 1 (linear)"].get_xydata()
    assert np.log(ref[1, 1] / ref[0, 1]) == pytest.approx(np.log(ref[1, 0] / ref[0, 0]))
    assert by_label["constvel"].get_ydata().tolist() == pytest.approx([0.1, 1.0, 10.0])
    assert by_label["rvo"].get_ydata().tolist() == [2.0]  # no latency: the stages' sum
    path = plot_scaling(results, tmp_path / "bench" / "scaling.png")
    assert path.is_file() and cv2.imread(str(path)) is not None


# --- render -----------------------------------------------------------------------------------


def _images(folder: Path, count: int, shape: tuple[int, int] = (120, 160)) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for i in range(count):
        path = folder / f"{i + 1:06d}.jpg"
        cv2.imwrite(str(path), np.full((*shape, 3), 40, np.uint8))
        paths.append(path)
    return paths


def _boxes(rows: list[tuple[int, int, float, float, float, float]]) -> Boxes:
    a = np.array(rows, dtype=float).reshape(-1, 6)
    return Boxes.sorted_by_frame(frame=a[:, 0].astype(np.int64), id=a[:, 1].astype(np.int64),
                                 xywh=a[:, 2:6], conf=np.ones(len(a)))


# BGR of HSV(hue = id * 0.618034 mod 1, saturation 0.85, value 0.95), worked out from the HSV
# sector formulas (v = 0.95 -> 242, v (1 - s) -> 36), not with the code's colorsys: the colour is
# a fixed function of the id, the same in every process and on every machine.
ID_COLOURS = {0: (36, 36, 242), 1: (242, 96, 36), 3: (217, 36, 242), 7: (36, 242, 45),
              1000: (36, 78, 242)}


def test_id_colours_are_a_fixed_function_of_the_id_and_distinct() -> None:
    assert {i: id_colour(i) for i in ID_COLOURS} == ID_COLOURS
    assert id_colour(np.int64(7)) == ID_COLOURS[7]  # Boxes hand out numpy integers
    colours = [id_colour(i) for i in range(1, 50)]
    assert len(set(colours)) == 49
    assert all(max(c) == 242 and min(c) == 36 for c in colours)  # bright, saturated
    for a, b in zip(colours[:-1], colours[1:], strict=True):  # consecutive: far apart
        assert max(abs(x - y) for x, y in zip(a, b, strict=True)) > 150, (a, b)


def test_rendered_box_borders_have_their_ids_colour(tmp_path) -> None:
    images = _images(tmp_path / "img1", 2)
    outputs = _boxes([(1, 3, 20, 40, 30, 50), (1, 8, 90, 30, 40, 60), (2, 3, 25, 40, 30, 50)])
    paths = render_tracks(images, outputs, tmp_path / "out")
    assert [p.name for p in paths] == ["000001.png", "000002.png"]
    frame = cv2.imread(str(paths[0]))
    assert frame.shape == (120, 160, 3)
    c3, c8 = id_colour(3), id_colour(8)
    assert c3 != c8
    # box id 3: x 20..49, y 40..89; left edge, right edge and bottom edge mid-points
    for y, x in ((65, 20), (65, 49), (89, 35)):
        assert tuple(frame[y, x]) == c3
    for y, x in ((60, 90), (60, 129), (89, 110)):  # id 8: x 90..129, y 30..89
        assert tuple(frame[y, x]) == c8
    assert tuple(frame[65, 35]) != c3  # inside the box: the image, untouched
    # a tag with the id above the box, in the id's colour
    assert (frame[30:40, 20:30] == c3).all(axis=-1).any()
    second = cv2.imread(str(paths[1]))
    assert tuple(second[65, 25]) == c3 and tuple(second[60, 90]) != c8


def test_gt_is_drawn_thin_white(tmp_path) -> None:
    images = _images(tmp_path / "img1", 1)
    gt = Boxes.sorted_by_frame(frame=np.array([1, 1]), id=np.array([1, 2]),
                               xywh=np.array([[100.0, 20, 30, 30], [10, 10, 20, 20]]),
                               conf=np.array([1.0, 0.0]))
    paths = render_tracks(images, Boxes.empty(), tmp_path / "out", gt=gt)
    frame = cv2.imread(str(paths[0]))
    assert tuple(frame[35, 100]) == (255, 255, 255)
    assert tuple(frame[35, 101]) != (255, 255, 255)  # one pixel thin
    assert tuple(frame[15, 10]) != (255, 255, 255)  # not considered by the scorer: not drawn


def test_frames_without_an_image_are_skipped(tmp_path) -> None:
    images = _images(tmp_path / "img1", 3)
    images[1].unlink()
    images.append(tmp_path / "img1" / "000004.jpg")  # listed, never shipped
    outputs = _boxes([(f, 1, 10, 10, 20, 20) for f in range(1, 8)])
    paths = render_tracks(images, outputs, tmp_path / "out")
    assert [p.name for p in paths] == ["000001.png", "000003.png"]
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["000001.png", "000003.png"]


def test_unreadable_image_names_the_file(tmp_path) -> None:
    images = _images(tmp_path / "img1", 2)
    images[1].write_bytes(b"not a jpeg")
    with pytest.raises(ValueError, match="000002.jpg"):
        render_tracks(images, Boxes.empty(), tmp_path / "out")


def test_mp4_has_one_frame_per_image(tmp_path) -> None:
    images = _images(tmp_path / "img1", 5, shape=(64, 96))
    outputs = _boxes([(f, f % 2 + 1, 10, 10, 20, 20) for f in range(1, 6)])
    video = tmp_path / "video" / "out.mp4"
    assert render_tracks(images, outputs, video, mp4=True, fps=5.0) == [video]
    capture = cv2.VideoCapture(str(video))
    try:
        assert capture.isOpened()
        assert int(capture.get(cv2.CAP_PROP_FRAME_COUNT)) == 5
        assert int(capture.get(cv2.CAP_PROP_FRAME_WIDTH)) == 96
    finally:
        capture.release()


def test_mp4_writer_failure_is_a_clear_error(tmp_path) -> None:
    images = _images(tmp_path / "img1", 1)
    target = tmp_path / "blocked"
    target.mkdir()  # a folder where the video file should go
    with pytest.raises(RuntimeError, match="blocked"):
        render_tracks(images, Boxes.empty(), target, mp4=True)
