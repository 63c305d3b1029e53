"""HybridVLA's ensemble (vls.methods.hybrid): the gate switches exactly at θ, the average, and the
AR head's tokens, decoding and confidences."""

from __future__ import annotations

import math

import torch

from vls.methods.hybrid import ensemble, ensemble_gate
from vls.methods.nets import ARHead


def test_gate_switches_exactly_at_the_threshold():
    for theta in (0.90, 0.94, 0.96, 0.98):
        assert not ensemble_gate(theta, theta)  # "exceeds": equal is not enough
        assert ensemble_gate(math.nextafter(theta, 1.0), theta)
        assert not ensemble_gate(math.nextafter(theta, 0.0), theta)


def test_ensemble_averages_only_above_the_threshold():
    a_d, a_ar = torch.zeros(4, 3), torch.ones(4, 3)
    torch.testing.assert_close(ensemble(a_d, a_ar, 0.97, 0.96), torch.full((4, 3), 0.5))
    assert ensemble(a_d, a_ar, 0.96, 0.96) is a_d


def test_tokens_round_trip_within_half_a_bin_and_decoding_is_confident_where_trained():
    torch.manual_seed(0)
    head = ARHead(cond_dim=5, horizon=4, action_dim=2, bins=16, hidden=32)
    a = torch.rand(3, 4, 2) * 2 - 1
    back = head.detokenize(head.tokenize(a))
    assert (back - a).abs().max() <= 1.0 / 16 + 1e-6
    # fit one chunk for one feature vector: greedy decoding returns its bins, confidently
    c, target = torch.randn(1, 5), torch.rand(1, 4, 2) * 2 - 1
    tok = head.tokenize(target)
    opt = torch.optim.Adam(head.parameters(), lr=1e-2)
    for _ in range(150):
        loss = torch.nn.functional.cross_entropy(head.logits(c, tok).flatten(0, 2), tok.flatten())
        opt.zero_grad()
        loss.backward()
        opt.step()
    chunk, conf = head.decode(c)
    assert chunk.shape == (1, 4, 2) and conf.shape == (1, 8)
    torch.testing.assert_close(chunk, head.detokenize(tok))
    assert float(conf.mean()) > 0.9 and float(conf.max()) <= 1.0
