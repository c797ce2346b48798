"""Dataset adapters: files on disk to sequences (meta, gt, detections, frames)."""

from .boxes import Boxes
from .motfiles import read_detections, read_gt, read_results, write_results
from .notices import (
    DataWarning,
    DuplicateIdWarning,
    InferredInfoWarning,
    MissingFramesWarning,
    MissingImagesWarning,
)
from .registry import Dataset, dataset_names, get_dataset, resolve_data_root
from .rules import EvalRules, rules_for
from .seqinfo import SeqInfo, infer_seqinfo, read_seqinfo
from .sequence import Sequence
from .textio import DataError
from .traf import DuplicateReport, export_traf
from .verify import SequenceReport, format_reports, reports_to_dicts, verify

__all__ = [
    "Boxes",
    "DataError",
    "DataWarning",
    "Dataset",
    "DuplicateIdWarning",
    "DuplicateReport",
    "EvalRules",
    "InferredInfoWarning",
    "MissingFramesWarning",
    "MissingImagesWarning",
    "SeqInfo",
    "Sequence",
    "SequenceReport",
    "dataset_names",
    "export_traf",
    "format_reports",
    "get_dataset",
    "infer_seqinfo",
    "read_detections",
    "read_gt",
    "read_results",
    "read_seqinfo",
    "reports_to_dicts",
    "resolve_data_root",
    "rules_for",
    "verify",
    "write_results",
]
