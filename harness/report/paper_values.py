"""The RoadTrack paper's published numbers (Chandra et al. 2019, Tables I-IV), as printed.

Data only: `harness.tables` turns these into rows beside ours. Every value is transcribed from
the paper's LaTeX (shared/docs/roadtrack-paper.tex) unchanged, typos and inconsistencies
included (they are noted where they occur); tests/test_tables.py parses the .tex and checks
the transcription, so a typo here fails a test.

Each row is a tuple in the order of `COLUMNS`. `None` marks a figure the table does not print.
A printed "0" is written 0.0 for ratio columns (the same number). "IDS(%)" is a string, as
printed ("<0.1" cannot be a number); FN and IDS are whole counts (the paper's thousands
separators dropped).
"""

from __future__ import annotations

COLUMNS: tuple[str, ...] = (
    "block", "tracker", "FPS", "MT(%)", "ML(%)", "IDS", "IDS(%)", "FN", "FN(%)", "MOTP(%)",
    "MOTA(%)",
)

PaperRow = tuple[str, str, float, float, float, int, str | None, int, float | None, float, float]

# Which of our two MOTA columns the paper's "MOTA(%)" is, per table.
#
# - Tables I and IV use the paper's own convention, without false positives ("we exclude FP from
#   the calculation of MOTA for all methods"): our column `MOTA_noFP`. Table I shows it row by
#   row: MOTA = 100 - FN% - IDS%, e.g. Summary RoadTrack 100 - 24.0 - 0.2 = 75.8, MOTDT
#   100 - 29.3 - 0.1 = 70.6. Table IV's SimCAI row is Table I's Summary RoadTrack row, and its
#   Const. Vel row fits too (100 - 33.3 - 0.0 = 66.7).
# - Tables II and III report what the MOTChallenge server computes, standard MOTA with false
#   positives: our column `MOTA`. Their peers' rows are leaderboard entries (the server prints
#   standard MOTA only), and RoadTrack's rows are its test-set submissions to the same server;
#   its low MOTA beside the best FN and ML of the table (12.2 on KITTI-16) is what false
#   positives do to standard MOTA, which the paper discusses in its analysis of results.
MOTA_CONVENTION: dict[int, str] = {1: "MOTA_noFP", 2: "MOTA", 3: "MOTA", 4: "MOTA_noFP"}

# The \label of each table in the paper's LaTeX (the paper's own numbering is by position).
TEX_LABELS: dict[int, str] = {1: "comparison", 2: "table3", 3: "tab:compare_on_MOT", 4: "table4"}

# Table I: TRAF, per sequence TRAF1..TRAF6 (the paper never says which video each is) and the
# Summary over all six. Detections: Mask R-CNN, shared by all three trackers.
TABLE_I: tuple[PaperRow, ...] = (
    ("TRAF1", "MOTDT", 37.9, 0.0, 98.2, 15, "<0.1", 18764, 33.0, 63.3, 67.0),
    ("TRAF1", "MDP", 9.3, 0.0, 98.2, 21, "<0.1", 18667, 32.8, 60.1, 67.1),
    ("TRAF1", "RoadTrack", 43.9, 0.0, 95.6, 163, "0.3", 17953, 31.6, 58.8, 68.1),
    ("TRAF2", "MOTDT", 41.6, 0.0, 98.8, 17, "<0.1", 18201, 32.7, 60.3, 67.3),
    ("TRAF2", "MDP", 20.9, 0.0, 100.0, 7, "<0.1", 18105, 32.5, 59.6, 67.5),
    ("TRAF2", "RoadTrack", 12.3, 0.0, 92.3, 55, "0.1", 17202, 30.9, 60.8, 69.0),
    ("TRAF3", "MOTDT", 50.7, 3.3, 67.1, 64, "<0.1", 34883, 27.0, 69.6, 72.9),
    ("TRAF3", "MDP", 51.8, 0.0, 100.0, 0, "0.0", 43057, 33.3, 69.2, 66.7),
    ("TRAF3", "RoadTrack", 36.6, 32.2, 40.0, 62, "<0.1", 19521, 15.1, 70.1, 84.8),
    ("TRAF4", "MOTDT", 36.6, 1.2, 76.3, 123, "0.1", 54849, 29.0, 65.3, 70.9),
    ("TRAF4", "MDP", 9.0, 1.2, 87.2, 16, "<0.1", 59097, 31.3, 66.2, 68.7),
    ("TRAF4", "RoadTrack", 40.6, 6.0, 54.6, 266, "0.1", 47444, 25.1, 65.1, 74.7),
    ("TRAF5", "MOTDT", 36.0, 0.7, 75.9, 221, "0.2", 33774, 28.9, 63.2, 70.9),
    ("TRAF5", "MDP", 22.5, 0.0, 98.4, 6, "<0.1", 38091, 32.6, 64.9, 67.3),
    ("TRAF5", "RoadTrack", 41.4, 1.5, 55.7, 299, "0.3", 24860, 21.3, 63.1, 78.4),
    ("TRAF6", "MOTDT", 33.0, 0.0, 87.5, 161, "0.1", 58212, 29.4, 63.3, 70.5),
    ("TRAF6", "MDP", 4.3, 0.0, 99.3, 0, "0.0", 65687, 33.2, 68.6, 66.8),
    ("TRAF6", "RoadTrack", 14.6, 0.7, 67.8, 283, "0.1", 52017, 26.3, 62.8, 73.6),
    ("Summary", "MOTDT", 34.7, 0.9, 83.6, 601, "0.1", 218683, 29.3, 65.5, 70.6),
    ("Summary", "MDP", 10.1, 0.2, 97.0, 50, "<0.1", 242704, 32.6, 65.3, 67.4),
    ("Summary", "RoadTrack", 31.6, 7.0, 66.9, 1128, "0.2", 178997, 24.0, 65.7, 75.8),
)

# Table II: the KITTI-16 sequence of 2D MOT15 (a test sequence: scored by the server).
# RoadTrack's ML 11.7 is printed (and bold) beside peers' 11.8: transcribed as printed.
TABLE_II: tuple[PaperRow, ...] = (
    ("KITTI-16", "AP_HWDPL_p", 6.7, 17.6, 11.8, 18, None, 831, None, 72.6, 40.7),
    ("KITTI-16", "RAR_15_pub", 5.4, 0.0, 17.6, 18, None, 809, None, 70.9, 41.2),
    ("KITTI-16", "AMIR15", 1.9, 11.8, 11.8, 18, None, 714, None, 71.7, 50.4),
    ("KITTI-16", "HybridDAT", 4.6, 5.9, 17.6, 10, None, 706, None, 72.6, 46.3),
    ("KITTI-16", "AM", 0.5, 5.9, 17.6, 19, None, 805, None, 70.5, 40.6),
    ("KITTI-16", "RoadTrack", 28.9, 29.4, 11.7, 15, None, 668, None, 71.3, 12.2),
)

# Table III: the full 2D MOT15 and MOT16 benchmarks (test sets, via the server).
TABLE_III: tuple[PaperRow, ...] = (
    ("2D MOT15", "AMIR15", 1.9, 15.8, 26.8, 1026, None, 29397, None, 71.7, 37.6),
    ("2D MOT15", "HybridDAT", 4.6, 11.4, 42.2, 358, None, 31140, None, 72.6, 35.0),
    ("2D MOT15", "AM", 0.5, 11.4, 43.4, 348, None, 34848, None, 70.5, 34.3),
    ("2D MOT15", "AP_HWDPL_p", 6.7, 8.7, 37.4, 586, None, 33203, None, 72.6, 38.5),
    ("2D MOT15", "RoadTrack", 28.9, 18.6, 32.7, 429, None, 27499, None, 75.6, 20.0),
    ("MOT16", "EAMTT_pub", 11.8, 7.9, 49.1, 965, None, 102452, None, 75.1, 38.8),
    ("MOT16", "RAR16pub", 0.9, 13.2, 41.9, 648, None, 91173, None, 74.8, 45.9),
    ("MOT16", "STAM16", 0.2, 14.6, 43.6, 473, None, 91117, None, 74.9, 46.0),
    ("MOT16", "MOTDT", 20.6, 15.2, 38.3, 792, None, 85431, None, 74.8, 47.6),
    ("MOT16", "AMIR", 1.0, 14.0, 41.6, 774, None, 92856, None, 75.8, 47.2),
    ("MOT16", "RoadTrack", 18.8, 20.3, 36.1, 722, None, 78413, None, 75.5, 40.9),
)

# Table IV: the motion-model ablation on TRAF (all six sequences, as Table I's Summary).
# As printed: FPS "30" for all ("approximately 30 fps", says the caption); Const. Vel's FN is
# printed "247,738(33.3\&)" (a typo for 33.3 %); SF's and RVO's MOTA (66.3, 66.9) do not equal
# 100 - FN% - IDS% (66.9, 66.8) as the other rows do.
TABLE_IV: tuple[PaperRow, ...] = (
    ("TRAF", "Const. Vel", 30.0, 0.0, 100.0, 11, None, 247738, 33.3, 66.3, 66.7),
    ("TRAF", "SF", 30.0, 0.1, 98.6, 147, None, 246528, 33.1, 63.8, 66.3),
    ("TRAF", "RVO", 30.0, 0.0, 100.0, 38, None, 247675, 33.2, 63.8, 66.9),
    ("TRAF", "SimCAI", 30.0, 7.0, 66.9, 1128, None, 178997, 24.0, 65.7, 75.8),
)

TABLES: dict[int, tuple[PaperRow, ...]] = {1: TABLE_I, 2: TABLE_II, 3: TABLE_III, 4: TABLE_IV}
