"""The torch twin of `trackers.motion.learned.forward`: same computation, same parameters.

DeepSets over the K nearest neighbours: each neighbour's (normalised) features go through a
two-layer ReLU MLP, the masked mean and the masked max over neighbours are concatenated with
the agent's own (normalised) features, and a three-layer MLP head (ReLU, ReLU, linear) gives
the correction in box heights per frame. The max is taken as numpy takes it: over every slot
with the masked-out ones set to 0 (the hidden values are >= 0 after the ReLU, so an agent with
no neighbour gets 0, as does the mean).

Parameter layout: numpy computes x @ W with W of shape (in, out); a torch Linear keeps
(out, in), so `export_arrays` transposes. The last layer starts at zero, so the untrained
network's correction is exactly 0 and the model is then `constvel-fit`.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import torch
from torch import nn

from roadtrack.trackers.motion.learned import LAYERS, NORMS

# torch module attribute -> the numpy arrays' names (weight, bias)
_LINEARS = (("nbr1", "nbr_w1", "nbr_b1"), ("nbr2", "nbr_w2", "nbr_b2"),
            ("head1", "head_w1", "head_b1"), ("head2", "head_w2", "head_b2"),
            ("head3", "head_w3", "head_b3"))


class MotionNet(nn.Module):
    """own (n, own_size), nbr (n, K, nbr_size), mask (n, K) -> correction (n, 2)."""

    def __init__(self, own_size: int, nbr_size: int, hidden: int = 32, head: int = 64,
                 dtype: torch.dtype = torch.float32) -> None:
        super().__init__()
        if min(own_size, nbr_size, hidden, head) < 1:
            raise ValueError(f"network sizes must be >= 1, got own {own_size}, nbr "
                             f"{nbr_size}, hidden {hidden}, head {head}")
        self.own_size, self.nbr_size, self.hidden, self.head = own_size, nbr_size, hidden, head
        self.nbr1 = nn.Linear(nbr_size, hidden, dtype=dtype)
        self.nbr2 = nn.Linear(hidden, hidden, dtype=dtype)
        self.head1 = nn.Linear(own_size + 2 * hidden, head, dtype=dtype)
        self.head2 = nn.Linear(head, head, dtype=dtype)
        self.head3 = nn.Linear(head, 2, dtype=dtype)
        nn.init.zeros_(self.head3.weight)  # untrained: correction 0, the model is the baseline
        nn.init.zeros_(self.head3.bias)
        self.register_buffer("own_mean", torch.zeros(own_size, dtype=dtype))
        self.register_buffer("own_std", torch.ones(own_size, dtype=dtype))
        self.register_buffer("nbr_mean", torch.zeros(nbr_size, dtype=dtype))
        self.register_buffer("nbr_std", torch.ones(nbr_size, dtype=dtype))

    def set_norms(self, own_mean: np.ndarray, own_std: np.ndarray, nbr_mean: np.ndarray,
                  nbr_std: np.ndarray) -> None:
        for name, value in (("own_mean", own_mean), ("own_std", own_std),
                            ("nbr_mean", nbr_mean), ("nbr_std", nbr_std)):
            buffer = getattr(self, name)
            buffer.copy_(torch.as_tensor(np.asarray(value), dtype=buffer.dtype))

    def forward(self, own: torch.Tensor, nbr: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        own = (own - self.own_mean) / self.own_std
        x = (nbr - self.nbr_mean) / self.nbr_std
        x = torch.relu(self.nbr1(x))
        x = torch.relu(self.nbr2(x))
        m = mask.unsqueeze(-1).to(x.dtype)
        count = m.sum(dim=1)
        mean = (x * m).sum(dim=1) / torch.clamp(count, min=1.0)
        if x.shape[1]:
            peak = torch.where(m > 0, x, torch.zeros_like(x)).amax(dim=1)
        else:
            peak = torch.zeros_like(mean)
        z = torch.cat([own, mean, peak], dim=1)
        z = torch.relu(self.head1(z))
        z = torch.relu(self.head2(z))
        return self.head3(z)


def export_arrays(net: MotionNet) -> dict[str, np.ndarray]:
    """The arrays `trackers.motion.learned.forward` and `save_weights` take (float64)."""
    out: dict[str, np.ndarray] = {}
    with torch.no_grad():
        for attr, w, b in _LINEARS:
            layer = getattr(net, attr)
            out[w] = layer.weight.detach().cpu().double().numpy().T.copy()
            out[b] = layer.bias.detach().cpu().double().numpy().copy()
        for name in NORMS:
            out[name] = getattr(net, name).detach().cpu().double().numpy().copy()
    assert set(out) == {*LAYERS, *NORMS}
    return out


def from_arrays(arrays: Mapping[str, np.ndarray], dtype: torch.dtype = torch.float64
                ) -> MotionNet:
    """A module holding the numpy arrays (`load_weights(...).arrays`), the inverse of
    `export_arrays`."""
    own_size, nbr_size = len(arrays["own_mean"]), len(arrays["nbr_mean"])
    hidden, head = arrays["nbr_w1"].shape[1], arrays["head_w1"].shape[1]
    net = MotionNet(own_size, nbr_size, hidden, head, dtype=dtype)
    with torch.no_grad():
        for attr, w, b in _LINEARS:
            layer = getattr(net, attr)
            layer.weight.copy_(torch.as_tensor(np.asarray(arrays[w]).T, dtype=dtype))
            layer.bias.copy_(torch.as_tensor(np.asarray(arrays[b]), dtype=dtype))
    net.set_norms(*(arrays[n] for n in NORMS))
    return net
