"""Mask R-CNN (torchvision `maskrcnn_resnet50_fpn_v2`, COCO) as an image detector.

- Weights: `weights=PATH` (the CLI's --weights), else torchvision's cache
  (`torch.hub.get_dir()/checkpoints/maskrcnn_resnet50_fpn_v2_coco-73cbd019.pth`); nothing is
  downloaded. `random_init=True` builds seeded random weights instead: for plumbing tests only,
  its detections are meaningless.
- Classes kept (`classes`): by default the COCO ids that map to an agent type
  (`trackers.agents.COCO_TO_AGENT`): person 1, bicycle 2, car 3, motorcycle 4, bus 6, truck 8.
  All other COCO classes are dropped inside the model, before its score threshold, NMS and
  per-image top-`max_detections` cut, so other objects never crowd out kept ones: their
  probability is moved to the background class, which leaves the kept classes' softmax scores
  exactly what the full 91-class model gives them.
- `proposals`: region proposals kept per image (torchvision's rpn_post_nms_top_n_test, 1000);
  the box head's cost is proportional to it.
- Input: BGR uint8 frames, converted to RGB float in [0, 1]; the model resizes them itself
  (shorter side `min_size`, longer at most `max_size`: torchvision's 800 / 1333) and returns
  boxes in the original pixels. Output boxes are xyxy -> xywh.
- On a GPU (`device=None` picks "cuda" when available) `half=True` runs under float16
  autocast (torchvision's box ops stay float32); on the CPU it is ignored.
- Masks never go through the Boxes interface. With `masks=True`, `detect_masks` also returns
  per-box boolean masks; with the default `masks=False` the mask branch is removed (faster).
- `fingerprint()` carries the weights file's sha256 (or "random-init-<seed>") and the device
  the model runs on, not the weights path.
"""

from __future__ import annotations

from collections.abc import Sequence as Seq
from typing import Any

import numpy as np

from roadtrack.harness.detection.base import Detector
from roadtrack.harness.detection.weights import file_sha256, load_into, resolve_weights
from roadtrack.trackers.agents import COCO_TO_AGENT

KEPT_COCO_CLASSES: tuple[int, ...] = tuple(sorted(COCO_TO_AGENT))
WEIGHTS_URL = "https://download.pytorch.org/models/maskrcnn_resnet50_fpn_v2_coco-73cbd019.pth"


def resolve_device(device: str | None) -> str:
    import torch

    if device is None:
        return "cuda" if torch.cuda.is_available() else "cpu"
    if device.startswith("cuda") and not torch.cuda.is_available():
        raise ValueError(f"device {device!r} asked for, but no CUDA GPU is available")
    return device


def seeded_model(build, seed: int):
    """`build()` under `torch.manual_seed(seed)`, leaving the caller's RNG state alone."""
    import torch

    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        return build()


def image_tensor(image: np.ndarray, device: str):
    """BGR uint8 (H, W, 3) -> RGB float (3, H, W) in [0, 1] on `device`."""
    import torch

    image = np.asarray(image)
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        raise ValueError(f"expected a BGR uint8 image (H, W, 3), got {image.dtype} {image.shape}")
    rgb = torch.from_numpy(np.ascontiguousarray(image[:, :, ::-1])).to(device)
    return rgb.permute(2, 0, 1).float().div_(255.0)


def xyxy_to_xywh(xyxy: np.ndarray) -> np.ndarray:
    xyxy = np.asarray(xyxy, np.float64).reshape(-1, 4)
    return np.column_stack([xyxy[:, :2], xyxy[:, 2:] - xyxy[:, :2]])


def keep_classes(predictor, classes: Seq[int]) -> None:
    """Make a torchvision box predictor fold the logits of dropped classes into background's.

    A forward hook sets the background logit to logsumexp(background, dropped) and the dropped
    ones to -inf: after the softmax, P(background) gains the dropped classes' probability and
    every kept class keeps exactly its own probability.
    """
    import torch

    dropped = torch.ones(predictor.cls_score.out_features, dtype=torch.bool)
    dropped[0] = False
    dropped[list(classes)] = False
    if not bool(dropped.any()):
        return

    def hook(module, inputs, output):
        logits, deltas = output
        mask = dropped.to(logits.device)
        background = torch.logsumexp(torch.cat([logits[:, :1], logits[:, mask]], dim=1), dim=1)
        logits = logits.masked_fill(mask, float("-inf"))
        logits[:, 0] = background.to(logits.dtype)
        return logits, deltas

    predictor.register_forward_hook(hook)


class MaskRCNN(Detector):
    name = "maskrcnn"

    def __init__(
        self,
        weights: str | None = None,
        random_init: bool = False,
        seed: int = 0,
        device: str | None = None,
        half: bool = True,
        batch_size: int = 4,
        score_threshold: float = 0.3,
        classes: Seq[int] = KEPT_COCO_CLASSES,
        min_size: int = 800,
        max_size: int = 1333,
        max_detections: int = 100,
        proposals: int = 1000,
        masks: bool = False,
    ) -> None:
        if random_init and weights is not None:
            raise ValueError(f"{self.name}: pass either weights or random_init, not both")
        if int(batch_size) < 1:
            raise ValueError(f"{self.name}: batch_size must be >= 1, got {batch_size}")
        if not 0.0 <= float(score_threshold) <= 1.0:
            raise ValueError(f"{self.name}: score_threshold must be in [0, 1], "
                             f"got {score_threshold}")
        if int(min_size) < 1 or int(max_size) < int(min_size):
            raise ValueError(f"{self.name}: need 1 <= min_size <= max_size")
        if int(max_detections) < 1 or int(proposals) < 1:
            raise ValueError(f"{self.name}: max_detections and proposals must be >= 1")
        unknown = sorted({int(c) for c in classes} - set(range(1, 91)))
        if unknown:
            raise ValueError(f"{self.name}: classes must be COCO category ids 1..90, "
                             f"got {unknown[0]}")
        self.weights = weights
        self.random_init = bool(random_init)
        self.seed = int(seed)
        self.device = resolve_device(device)
        self.half = bool(half) and self.device.startswith("cuda")
        self.batch_size = int(batch_size)
        self.score_threshold = float(score_threshold)
        self.classes = tuple(sorted({int(c) for c in classes}))
        self.min_size = int(min_size)
        self.max_size = int(max_size)
        self.max_detections = int(max_detections)
        self.proposals = int(proposals)
        self.masks = bool(masks)
        # Resolve now (a missing file fails at once); hash and build lazily, on first use.
        self._weights_path = None if random_init else resolve_weights(self.name, weights,
                                                                      WEIGHTS_URL)
        self._model = None

    def fingerprint(self) -> dict[str, Any]:
        out = super().fingerprint()
        out["classes"] = list(self.classes)
        out["weights"] = (f"random-init-{self.seed}" if self._weights_path is None
                          else f"sha256:{file_sha256(self._weights_path)}")
        return out

    @property
    def model(self):
        if self._model is None:
            self._model = self._build()
        return self._model

    def _build(self):
        from torchvision.models.detection import maskrcnn_resnet50_fpn_v2

        def build():
            return maskrcnn_resnet50_fpn_v2(
                weights=None, weights_backbone=None, num_classes=91,
                min_size=self.min_size, max_size=self.max_size,
                box_score_thresh=self.score_threshold,
                box_detections_per_img=self.max_detections,
                rpn_post_nms_top_n_test=self.proposals,
            )

        model = seeded_model(build, self.seed) if self._weights_path is None else build()
        if self._weights_path is not None:
            load_into(self.name, model, self._weights_path)
        keep_classes(model.roi_heads.box_predictor, self.classes)
        if not self.masks:  # RoIHeads.has_mask() is False: the mask branch is skipped
            model.roi_heads.mask_roi_pool = None
            model.roi_heads.mask_head = None
            model.roi_heads.mask_predictor = None
        return model.eval().to(self.device)

    def _forward(self, images: Seq[np.ndarray]) -> list[dict[str, np.ndarray]]:
        import torch

        results: list[dict[str, np.ndarray]] = []
        model = self.model
        for start in range(0, len(images), self.batch_size):
            batch = [image_tensor(im, self.device) for im in images[start:start + self.batch_size]]
            with torch.inference_mode(), torch.autocast("cuda", torch.float16,
                                                         enabled=self.half):
                outputs = model(batch)
            for out in outputs:
                labels = out["labels"].cpu().numpy().astype(np.int64)
                scores = out["scores"].float().cpu().numpy().astype(np.float64)
                keep = np.isin(labels, self.classes) & (scores >= self.score_threshold)
                row = {
                    "xywh": xyxy_to_xywh(out["boxes"].float().cpu().numpy()[keep]),
                    "scores": scores[keep], "classes": labels[keep],
                }
                if self.masks:
                    picked = torch.from_numpy(np.flatnonzero(keep)).to(out["masks"].device)
                    row["masks"] = (out["masks"][picked, 0] > 0.5).cpu().numpy()
                results.append(row)
        return results

    def detect_images(self, images: Seq[np.ndarray]
                      ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        return [(r["xywh"], r["scores"], r["classes"]) for r in self._forward(images)]

    def detect_masks(self, images: Seq[np.ndarray]
                     ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
        """As `detect_images`, plus boolean masks (k, H, W) per image; needs `masks=True`."""
        if not self.masks:
            raise ValueError(f"{self.name}: build it with masks=True to get masks")
        return [(r["xywh"], r["scores"], r["classes"], r["masks"]) for r in self._forward(images)]
