"""The parameters of `gt-noise`'s detection-error model, validated, and their YAML form.

A model has five parts, each a small frozen dataclass (the constructor is the schema):

- misses: `IndependentMisses` (each box missed independently, the original model) or
  `MarkovMisses` (per gt track, a two-state detected/lost Markov chain whose probabilities are
  logistic in the box's visibility v and height h, so a lost agent stays lost for a while);
- box: `BoxError`, an AR(1) process per track on (dx/w, dy/h, dw/w, dh/h) with bias, a scale
  that grows with occlusion and shrinks with height, and lag-1 correlation rho per component
  (rho 0, bias 0, constant scale: fresh noise every frame);
- false_positives: `ScatteredFalsePositives`, Poisson per frame, each in one frame only;
- clutter: `Clutter` or None, false objects that recur for several frames riding on an agent
  (a second or partial box) or on the background, which a tracker can turn into ghost tracks;
- scores: `BetaScores` (the original) or `QuantileScores` (fitted quantiles of a real
  detector's scores, by visibility for true detections: any score scale, ACF's included).

`visibility` says where v comes from: "annotated" (the gt's visibility column, MOT16/17/20),
"geometric" (1 - the occlusion by boxes in front, for gt without one: TRAF, MOT15, synth) or
"auto" (annotated where the gt has any visibility other than 1, else geometric).
`distractors` lists gt classes that the scorer ignores (conf 0) but a detector still sees
(MOT17's person on vehicle, static person, distractor, reflection: 2, 7, 8, 12): they are
simulated like agents (by their own miss chain, `distractor_misses`, where given), so their
detections are false positives of the statistics and are forgiven by the tracking scorer, as a
real detector's are.

The original model is the special case IndependentMisses, rho 0, bias 0, sigma = jitter on all
four components, no clutter, Beta scores, geometric visibility, no distractors: the presets
`maskrcnn-like`, `clean` and `noisy` give the same detections, bit for bit, as before.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

# Features of the logistic miss model, in the order of its coefficients: the logit is
# piecewise linear in v (hinges at the quarters: detectors fail steeply between half and
# three-quarters visible) and linear in log height.
FEATURES = ("1", "v", "(v-0.25)+", "(v-0.5)+", "(v-0.75)+", "log2(h/128)")
VISIBILITY_SOURCES = ("auto", "annotated", "geometric")


def _number(where: str, value: Any, low: float = -math.inf, high: float = math.inf,
            low_open: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{where} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value) or value < low or value > high or (low_open and value == low):
        bound = f"{'>' if low_open else '>='} {low:g}" if high == math.inf else \
            f"in [{low:g}, {high:g}]"
        raise ValueError(f"{where} must be a finite number {bound}, got {value!r}")
    return value


def _vector(where: str, value: Any, length: int, low: float = -math.inf,
            high: float = math.inf) -> tuple[float, ...]:
    if not isinstance(value, (list, tuple)) or len(value) != length:
        raise ValueError(f"{where} must be a list of {length} numbers, got {value!r}")
    return tuple(_number(f"{where}[{i}]", v, low, high) for i, v in enumerate(value))


@dataclass(frozen=True)
class IndependentMisses:
    """P(miss) = base_miss + occlusion_miss * (1 - v)^2 + small_miss * (h < small_height)."""

    base_miss: float = 0.05
    occlusion_miss: float = 0.6
    small_miss: float = 0.2
    small_height: float = 20.0

    def __post_init__(self) -> None:
        for name in ("base_miss", "occlusion_miss", "small_miss"):
            object.__setattr__(self, name, _number(f"misses.{name}", getattr(self, name), 0, 1))
        object.__setattr__(self, "small_height",
                           _number("misses.small_height", self.small_height, 0))


@dataclass(frozen=True)
class MarkovMisses:
    """P(detected) = sigmoid(coefficients . FEATURES), with one set of coefficients for a
    track's first frame (or its first after a gap in the gt), one for the frame after a
    detection (`stay`) and one for the frame after a miss (`recover`). Heights are clipped to
    `height_range`, the range the coefficients were fitted on."""

    first: tuple[float, ...]
    stay: tuple[float, ...]
    recover: tuple[float, ...]
    height_range: tuple[float, float] = (16.0, 1024.0)

    def __post_init__(self) -> None:
        for name in ("first", "stay", "recover"):
            object.__setattr__(self, name, _vector(f"misses.{name}", getattr(self, name),
                                                   len(FEATURES)))
        lo, hi = _vector("misses.height_range", self.height_range, 2, 1e-3)
        if lo > hi:
            raise ValueError(f"misses.height_range must be [low, high], got {[lo, hi]}")
        object.__setattr__(self, "height_range", (lo, hi))


@dataclass(frozen=True)
class BoxError:
    """Per track, e_t = rho^k e_(t-k) + sqrt(1 - rho^2k) N(0, 1) between detections k frames
    apart; the box is gt + (bias + s e) (w, h, w, h), widths and heights kept >= 1 px, with
    s = sigma exp(occlusion_scale (1 - v) + height_scale log2(h/128)), log2(h/128) clipped to
    [-3, 3] (16 to 1024 px)."""

    bias: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    sigma: tuple[float, float, float, float] = (0.04, 0.04, 0.04, 0.04)
    rho: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    occlusion_scale: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    height_scale: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "bias", _vector("box.bias", self.bias, 4))
        object.__setattr__(self, "sigma", _vector("box.sigma", self.sigma, 4, 0))
        for name in ("occlusion_scale", "height_scale"):
            object.__setattr__(self, name, _vector(f"box.{name}", getattr(self, name), 4,
                                                   -5, 5))
        rho = _vector("box.rho", self.rho, 4, 0, 1)
        if max(rho) >= 1:
            raise ValueError(f"box.rho must be < 1 (1 never changes the error), got {list(rho)}")
        object.__setattr__(self, "rho", rho)


@dataclass(frozen=True)
class ScatteredFalsePositives:
    """Poisson(per_frame) a frame, each of one frame: the size of a random gt box of the frame,
    1 to 3 box sizes away from another (uniform over the frame where it has none)."""

    per_frame: float = 0.5

    def __post_init__(self) -> None:
        object.__setattr__(self, "per_frame",
                           _number("false_positives.per_frame", self.per_frame, 0))


@dataclass(frozen=True)
class Clutter:
    """False objects that recur. Births: Poisson(births) a frame on the background (still, at
    a uniform position, the size of a random gt box) and Poisson(agent_births) per agent of the
    frame riding on that agent, at an offset (dx/w, dy/h, log w ratio, log h ratio) of its box
    drawn from N(offset_mean, offset_cov), until it leaves. A share `single` lives one frame,
    the rest 2 + Geometric frames (mean 2 + extra_life). Boxes jitter by BoxError's sigma."""

    births: float = 0.0
    agent_births: float = 0.0
    single: float = 0.5
    extra_life: float = 0.0
    offset_mean: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    offset_cov: tuple[float, ...] = (0.0,) * 16  # 4 x 4, row-major

    def __post_init__(self) -> None:
        object.__setattr__(self, "births", _number("clutter.births", self.births, 0))
        object.__setattr__(self, "agent_births",
                           _number("clutter.agent_births", self.agent_births, 0, 1))
        object.__setattr__(self, "single", _number("clutter.single", self.single, 0, 1))
        object.__setattr__(self, "extra_life",
                           _number("clutter.extra_life", self.extra_life, 0))
        object.__setattr__(self, "offset_mean",
                           _vector("clutter.offset_mean", self.offset_mean, 4))
        cov = _vector("clutter.offset_cov", self.offset_cov, 16)
        matrix = np.array(cov).reshape(4, 4)
        if not np.allclose(matrix, matrix.T) or np.linalg.eigvalsh(matrix).min() < -1e-9:
            raise ValueError("clutter.offset_cov must be a symmetric positive semi-definite "
                             "4 x 4 matrix (16 numbers, row-major)")
        object.__setattr__(self, "offset_cov", cov)


@dataclass(frozen=True)
class BetaScores:
    """True detections Beta(tp_a, tp_b) * (1 - occlusion_score * (1 - v)); false ones
    Beta(fp_a, fp_b)."""

    tp_a: float = 5.0
    tp_b: float = 1.5
    fp_a: float = 1.5
    fp_b: float = 4.0
    occlusion_score: float = 0.5

    def __post_init__(self) -> None:
        for name in ("tp_a", "tp_b", "fp_a", "fp_b"):
            object.__setattr__(self, name, _number(f"scores.{name}", getattr(self, name), 0,
                                                   low_open=True))
        object.__setattr__(self, "occlusion_score",
                           _number("scores.occlusion_score", self.occlusion_score, 0, 1))


@dataclass(frozen=True)
class QuantileScores:
    """Scores drawn by inverse CDF from quantiles at evenly spaced probabilities 0..1: `tp` has
    one list per visibility bin [0, .25), [.25, .5), [.5, .75), [.75, 1]; `fp` one list."""

    tp: tuple[tuple[float, ...], ...]
    fp: tuple[float, ...]

    def __post_init__(self) -> None:
        if not isinstance(self.tp, (list, tuple)) or len(self.tp) != 4:
            raise ValueError("scores.tp must hold 4 lists of quantiles (one per visibility bin)")
        lists = [self.fp, *self.tp]
        size = len(self.fp) if isinstance(self.fp, (list, tuple)) else 0
        if size < 2:
            raise ValueError("scores.fp must be a list of at least 2 quantiles")
        checked = []
        for i, values in enumerate(lists):
            where = "scores.fp" if i == 0 else f"scores.tp[{i - 1}]"
            q = _vector(where, values, size)
            if any(b < a for a, b in zip(q, q[1:], strict=False)):
                raise ValueError(f"{where}: quantiles must not decrease")
            checked.append(q)
        object.__setattr__(self, "fp", checked[0])
        object.__setattr__(self, "tp", tuple(checked[1:]))


MISSES = {"independent": IndependentMisses, "markov": MarkovMisses}
SCORES = {"beta": BetaScores, "quantile": QuantileScores}


@dataclass(frozen=True)
class NoiseModel:
    misses: IndependentMisses | MarkovMisses
    box: BoxError
    false_positives: ScatteredFalsePositives
    scores: BetaScores | QuantileScores
    clutter: Clutter | None = None
    visibility: str = "geometric"
    distractors: tuple[int, ...] = ()
    distractor_misses: MarkovMisses | None = None  # None: as `misses`

    def __post_init__(self) -> None:
        if self.distractor_misses is not None and not isinstance(self.misses, MarkovMisses):
            raise ValueError("distractor_misses needs Markov misses")
        if self.visibility not in VISIBILITY_SOURCES:
            raise ValueError(f"visibility must be one of {', '.join(VISIBILITY_SOURCES)}, "
                             f"got {self.visibility!r}")
        if not isinstance(self.distractors, (list, tuple)) or not all(
                isinstance(c, int) and not isinstance(c, bool) for c in self.distractors):
            raise ValueError(f"distractors must be a list of gt class numbers, "
                             f"got {self.distractors!r}")
        object.__setattr__(self, "distractors", tuple(self.distractors))

    def to_dict(self) -> dict[str, Any]:
        """Plain data (lists, numbers, strings), the YAML and fingerprint form."""
        def part(obj: Any, kinds: dict[str, type]) -> dict[str, Any]:
            kind = next(k for k, t in kinds.items() if isinstance(obj, t))
            return {"kind": kind, **_plain(asdict(obj))}

        return {
            "visibility": self.visibility, "distractors": list(self.distractors),
            "misses": part(self.misses, MISSES),
            "distractor_misses": None if self.distractor_misses is None
            else part(self.distractor_misses, MISSES),
            "box": _plain(asdict(self.box)),
            "false_positives": _plain(asdict(self.false_positives)),
            "clutter": None if self.clutter is None else _plain(asdict(self.clutter)),
            "scores": part(self.scores, SCORES),
        }

    @classmethod
    def from_dict(cls, data: Any, where: str = "model") -> NoiseModel:
        """The inverse of to_dict; every key checked, unknown ones refused."""
        if not isinstance(data, dict):
            raise ValueError(f"{where} must be a mapping")
        known = {"visibility", "distractors", "misses", "distractor_misses", "box",
                 "false_positives", "clutter", "scores"}
        _no_unknown(where, data, known)
        for key in ("misses", "box", "scores"):
            if key not in data:
                raise ValueError(f"{where}: '{key}' is required")

        def build(key: str, kinds: dict[str, type] | None, default: type | None = None) -> Any:
            section = data.get(key)
            if section is None:
                return None if default is None else default()
            if not isinstance(section, dict):
                raise ValueError(f"{where}.{key} must be a mapping")
            section = dict(section)
            if kinds is not None:
                kind = section.pop("kind", None)
                if kind not in kinds:
                    raise ValueError(f"{where}.{key}.kind must be one of "
                                     f"{', '.join(kinds)}, got {kind!r}")
                target = kinds[kind]
            else:
                target = default
            _no_unknown(f"{where}.{key}", section, {f.name for f in fields(target)})
            try:
                return target(**section)
            except TypeError as exc:
                raise ValueError(f"{where}.{key}: {exc}") from None

        return cls(
            misses=build("misses", MISSES), box=build("box", None, BoxError),
            false_positives=build("false_positives", None, ScatteredFalsePositives),
            clutter=None if data.get("clutter") is None else build("clutter", None, Clutter),
            scores=build("scores", SCORES), visibility=data.get("visibility", "geometric"),
            distractors=tuple(data.get("distractors") or ()),
            distractor_misses=None if data.get("distractor_misses") is None
            else build("distractor_misses", {"markov": MarkovMisses}),
        )


def _no_unknown(where: str, data: dict, known: set[str]) -> None:
    unknown = sorted(set(map(str, data)) - known)
    if unknown:
        raise ValueError(f"{where}: unknown key {unknown[0]!r}; known: {', '.join(sorted(known))}")


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value
