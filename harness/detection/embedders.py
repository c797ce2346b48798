"""Appearance embedders: a CNN (torchvision backbone or a TorchScript re-ID model) and HSV
colour histograms. Both take a BGR uint8 frame and boxes (k, 4) xywh px and return (k, d)
float32 rows of unit L2 norm.

Crops: boxes are clipped to the image (outward to whole pixels: floor of the top-left, ceil of
the bottom-right); a box with nothing left inside the image (or non-finite) gives a zero row.

- `cnn`: crops resized to 128 x 64 (h x w, as DeepSORT's re-ID net takes them), RGB, ImageNet
  mean / std, batched (`batch_size`), on the GPU when there is one (`device=None`). Either a
  torchvision backbone (`backbone` "resnet18" -> d = 512 or "resnet50" -> d = 2048; the
  global-average-pooled features before the classifier) with ImageNet weights from `weights=PATH`
  or torchvision's cache (resnet18-f37072fd.pth, resnet50-11ad3fa6.pth; nothing downloads), or
  `random_init=True` (seeded; tests only); or `model=PATH`: a TorchScript file (`torch.jit.load`)
  mapping (B, 3, 128, 64) normalised crops to (B, d). `fingerprint()` carries the sha256 of
  whichever file is used, not its path.
  A TorchScript model is code: `torch.jit.load` executes it, and `weights_only` (which keeps
  the ResNet weights files to tensors) does not cover it. So it is loaded only from the path
  given as `model=PATH` (an existing regular file; no default, no search path, no environment
  fallback) and only with the bytes hashed when the embedder was made (`torchscript.py`).
- `hist`: an HSV histogram (`cv2.calcHist`, `bins` for H, S, V over OpenCV's ranges H [0, 180),
  S and V [0, 256)), flattened; offline, no weights.
"""

from __future__ import annotations

from collections.abc import Sequence as Seq
from typing import Any

import numpy as np

from roadtrack.harness.detection.base import Embedder
from roadtrack.harness.detection.maskrcnn import resolve_device, seeded_model
from roadtrack.harness.detection.torchscript import load_torchscript, torchscript_file
from roadtrack.harness.detection.weights import file_sha256, load_into, resolve_weights

CROP_HW = (128, 64)
IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)
# backbone -> (feature size, torchvision ImageNet weights URL: the DEFAULT weights)
BACKBONES = {
    "resnet18": (512, "https://download.pytorch.org/models/resnet18-f37072fd.pth"),
    "resnet50": (2048, "https://download.pytorch.org/models/resnet50-11ad3fa6.pth"),
}


def _check_image(image: np.ndarray) -> np.ndarray:
    image = np.asarray(image)
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        raise ValueError(f"expected a BGR uint8 image (H, W, 3), got {image.dtype} {image.shape}")
    return image


def crop_windows(shape: tuple[int, ...], boxes_xywh: np.ndarray) -> list[tuple | None]:
    """Per box the clipped pixel window (x0, y0, x1, y1), or None where nothing is left."""
    height, width = shape[:2]
    boxes = np.asarray(boxes_xywh, np.float64).reshape(-1, 4)
    out: list[tuple | None] = []
    for x, y, w, h in boxes:
        if not np.all(np.isfinite((x, y, w, h))):
            out.append(None)
            continue
        x0, y0 = max(0, int(np.floor(x))), max(0, int(np.floor(y)))
        x1, y1 = min(width, int(np.ceil(x + w))), min(height, int(np.ceil(y + h)))
        out.append((x0, y0, x1, y1) if x1 > x0 and y1 > y0 else None)
    return out


def l2_normalise(features: np.ndarray) -> np.ndarray:
    features = np.asarray(features, np.float32)
    norms = np.linalg.norm(features, axis=1, keepdims=True)
    return np.divide(features, norms, out=np.zeros_like(features), where=norms > 0)


class CNNEmbedder(Embedder):
    name = "cnn"

    def __init__(
        self,
        backbone: str = "resnet18",
        model: str | None = None,
        weights: str | None = None,
        random_init: bool = False,
        seed: int = 0,
        device: str | None = None,
        batch_size: int = 64,
    ) -> None:
        if backbone not in BACKBONES:
            raise ValueError(f"{self.name}: unknown backbone {backbone!r}; "
                             f"known: {', '.join(BACKBONES)}")
        if model is not None and (weights is not None or random_init):
            raise ValueError(f"{self.name}: a TorchScript model takes no weights or random_init")
        if random_init and weights is not None:
            raise ValueError(f"{self.name}: pass either weights or random_init, not both")
        if int(batch_size) < 1:
            raise ValueError(f"{self.name}: batch_size must be >= 1, got {batch_size}")
        self.backbone = backbone
        self.model = model
        self.weights = weights
        self.random_init = bool(random_init)
        self.seed = int(seed)
        self.device = resolve_device(device)
        self.batch_size = int(batch_size)
        self._model_sha256: str | None = None
        if model is not None:  # never resolve_weights: no fallback may pick a program to run
            self._file = torchscript_file(f"{self.name} model", model)
            self._model_sha256 = file_sha256(self._file)
        elif random_init:
            self._file = None
        else:
            self._file = resolve_weights(f"{self.name} ({backbone})", weights,
                                         BACKBONES[backbone][1])
        self._net = None
        self._dim: int | None = None if model is not None else BACKBONES[backbone][0]

    def fingerprint(self) -> dict[str, Any]:
        out = super().fingerprint()
        if self._model_sha256 is not None:  # the bytes that will be loaded, not the file now
            out["model"], out["backbone"] = f"sha256:{self._model_sha256}", None
        else:
            digest = None if self._file is None else f"sha256:{file_sha256(self._file)}"
            out["weights"] = digest or f"random-init-{self.seed}"
        return out

    @property
    def net(self):
        if self._net is None:
            self._net = self._build()
        return self._net

    def _build(self):
        import torch

        if self._model_sha256 is not None:
            return load_torchscript(f"{self.name} model", self._file, self._model_sha256,
                                    self.device).eval()
        import torchvision.models as tvm

        def build():
            return getattr(tvm, self.backbone)(weights=None)

        net = seeded_model(build, self.seed) if self._file is None else build()
        if self._file is not None:
            load_into(f"{self.name} ({self.backbone})", net, self._file)
        net.fc = torch.nn.Identity()  # global-average-pooled features
        return net.eval().to(self.device)

    @property
    def dim(self) -> int:
        if self._dim is None:  # a TorchScript model: ask it
            self._dim = int(self._run(np.zeros((1, *CROP_HW, 3), np.uint8)).shape[1])
        return self._dim

    def _run(self, crops: np.ndarray) -> np.ndarray:
        """(n, 128, 64, 3) BGR uint8 crops -> (n, d) float32 raw features."""
        import torch

        mean = torch.tensor(IMAGENET_MEAN, device=self.device).view(1, 3, 1, 1)
        std = torch.tensor(IMAGENET_STD, device=self.device).view(1, 3, 1, 1)
        out = []
        for start in range(0, len(crops), self.batch_size):
            batch = torch.from_numpy(np.ascontiguousarray(
                crops[start:start + self.batch_size, :, :, ::-1])).to(self.device)
            batch = (batch.permute(0, 3, 1, 2).float().div_(255.0) - mean) / std
            with torch.inference_mode():
                features = self.net(batch)
            if features.ndim != 2 or features.shape[0] != len(batch):
                raise ValueError(f"{self.name}: the model returned {tuple(features.shape)} for "
                                 f"{len(batch)} crops; expected (B, d)")
            out.append(features.float().cpu().numpy())
        return np.concatenate(out).astype(np.float32, copy=False)

    def embed(self, image: np.ndarray, boxes_xywh: np.ndarray) -> np.ndarray:
        import cv2

        image = _check_image(image)
        windows = crop_windows(image.shape, boxes_xywh)
        valid = [i for i, win in enumerate(windows) if win is not None]
        out = np.zeros((len(windows), self.dim), np.float32)
        if valid:
            crops = np.stack([
                cv2.resize(image[y0:y1, x0:x1], CROP_HW[::-1], interpolation=cv2.INTER_LINEAR)
                for x0, y0, x1, y1 in (windows[i] for i in valid)
            ])
            out[valid] = l2_normalise(self._run(crops))
        return out


class HistEmbedder(Embedder):
    name = "hist"

    def __init__(self, bins: Seq[int] = (8, 8, 4)) -> None:
        bins = tuple(int(b) for b in bins)
        if len(bins) != 3 or min(bins) < 1:
            raise ValueError(f"{self.name}: bins must be three positive counts (H, S, V), "
                             f"got {bins}")
        self.bins = bins

    def fingerprint(self) -> dict[str, Any]:
        return {**super().fingerprint(), "bins": list(self.bins)}

    def embed(self, image: np.ndarray, boxes_xywh: np.ndarray) -> np.ndarray:
        import cv2

        image = _check_image(image)
        windows = crop_windows(image.shape, boxes_xywh)
        out = np.zeros((len(windows), int(np.prod(self.bins))), np.float32)
        for i, win in enumerate(windows):
            if win is None:
                continue
            x0, y0, x1, y1 = win
            hsv = cv2.cvtColor(np.ascontiguousarray(image[y0:y1, x0:x1]), cv2.COLOR_BGR2HSV)
            hist = cv2.calcHist([hsv], [0, 1, 2], None, list(self.bins), [0, 180, 0, 256, 0, 256])
            out[i] = hist.ravel()
        return l2_normalise(out)
