"""The SimCAI numba paths against their numpy reference: identical decisions, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from roadtrack.trackers.motion import MotionState, get_motion_model
from roadtrack.trackers.motion.interaction_kernel import interaction_step_fast
from roadtrack.trackers.motion.interactions import interaction_step, resolve_type_params

# Parameters that make agents interact and merge often, so every branch is exercised.
EAGER = {t: {"tau": 2, "phi": 60, "d_soc": 3.0, "d_pub": 5.0, "rho": 0.6}
         for t in ("pedestrian", "unknown", "car")}


def _scene(rng, n):
    ids = rng.choice(1000, n, replace=False)
    p = rng.uniform(0, 300, (n, 2))
    v = rng.normal(0, 3, (n, 2))
    v[rng.random(n) < 0.1] = 0  # no steering cone
    if n > 3:
        p[1] = p[0]  # coincident agents
    return ids, p, v


@pytest.mark.parametrize("cap, steer, converging", [(10, 1.0, False), (None, 1.0, False),
                                                    (3, 1.0, False), (10, 0.4, True)])
def test_interaction_kernel_equals_numpy_over_frames(cap, steer, converging) -> None:
    rng = np.random.default_rng(0)
    table = resolve_type_params(EAGER)
    interacting = merged = 0
    for scene in range(60):
        n = int(rng.integers(0, 30)) if scene % 2 else int(rng.integers(49, 90))  # both paths
        ids, p, v = _scene(rng, n)
        params = table.per_agent(rng.choice([0, 1, 5], n), rng.uniform(20, 80, n))
        ref_carry = fast_carry = None
        for _ in range(5):
            ref = interaction_step(ids, p, v, params, 1.0, ref_carry, cap, steer, converging)
            fast = interaction_step_fast(ids, p, v, params, 1.0, fast_carry, cap, steer,
                                         converging)
            for name in ("partner", "merged", "pref_velocities", "meeting_time"):
                assert np.array_equal(getattr(ref, name), getattr(fast, name)), name
            for name in ("intent_pairs", "intent_frames", "merged_pairs"):
                assert np.array_equal(getattr(ref.carry, name), getattr(fast.carry, name)), name
            interacting += int((ref.partner >= 0).sum())
            merged += int(ref.merged.sum())
            ref_carry, fast_carry = ref.carry, fast.carry
            p = p + v + rng.normal(0, 0.5, (n, 2))
    assert interacting > 100 and merged > 50  # the comparison saw real decisions


def _rows(pairs: np.ndarray, values: np.ndarray | None = None) -> list[tuple]:
    extra = [()] * len(pairs) if values is None else [(x,) for x in values.tolist()]
    return sorted(tuple(r) + e for r, e in zip(pairs.tolist(), extra, strict=True))


@pytest.mark.parametrize("eager, departures", [
    (False, {}), (True, {}),
    (True, {"steer": 0.3, "converging_only": True, "vertical_scale": 3.0})])
def test_fused_simcai_frame_equals_reference_model(eager: bool, departures: dict) -> None:
    """`SimCAI` with its fused kernel (<= 160 tracks) == the numpy reference model."""
    rng = np.random.default_rng(1)
    params = {**({"type_params": EAGER} if eager else {}), **departures}
    for scene in range(40):
        n = int(rng.integers(0, 40)) if scene % 3 else int(rng.integers(40, 170))
        fast = get_motion_model("simcai", **params)
        ref = get_motion_model("simcai", use_numba=False, **params)
        ids, p, v = _scene(rng, n)
        sizes = np.column_stack([rng.uniform(10, 40, n), rng.uniform(20, 80, n)])
        types = rng.choice([0, 1, 5], n)
        fast_carry = ref_carry = None
        for _ in range(4):
            state = MotionState(ids, p, v, sizes, types)
            got, fast_carry = fast.predict(state, fast_carry)
            want, ref_carry = ref.predict(state, ref_carry)
            assert np.array_equal(got, want)
            # the same carry; above 48 tracks the reference lists k-d tree pairs in tree order
            assert _rows(fast_carry.intent_pairs, fast_carry.intent_frames) == _rows(
                ref_carry.intent_pairs, ref_carry.intent_frames)
            assert _rows(fast_carry.merged_pairs) == _rows(ref_carry.merged_pairs)
            p = p + v
