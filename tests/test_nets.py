"""Plain nets: shapes, the FIST details that matter, and the Gaussian KL against a hand value."""

import math

import torch

from lit_switch.nets.distance import BilinearCritic, StateEncoder
from lit_switch.nets.mlp import MLP
from lit_switch.nets.skill_vae import (
    LOG_STD_RANGE,
    InverseSkillDynamics,
    SkillDecoder,
    SkillEncoder,
    gaussian_kl,
)

B, H, D, A, Z = 4, 10, 30, 9, 10


def test_mlp_shapes_and_output_activation():
    m = MLP(6, 3, hidden=16, n_hidden=2, out_activation="tanh")
    assert sum(isinstance(x, torch.nn.Linear) for x in m.net) == 3
    y = m(torch.randn(5, 6) * 100)
    assert y.shape == (5, 3) and y.abs().max() <= 1
    assert MLP(6, 1, 16, 0)(torch.randn(2, 6)).shape == (2, 1)


def test_skill_encoder_decoder_prior_shapes():
    enc = SkillEncoder(D, A, Z, 128)
    mu, log_std = enc(torch.randn(B, H, D), torch.randn(B, H, A))
    assert mu.shape == log_std.shape == (B, Z)
    assert (log_std >= LOG_STD_RANGE[0]).all() and (log_std <= LOG_STD_RANGE[1]).all()
    # forget-gate bias: b_ih + b_hh = 1 on the f gate, 0 elsewhere
    f = enc.lstm.bias_ih_l0 + enc.lstm.bias_hh_l0
    assert torch.allclose(f[128:256], torch.ones(128)) and f[:128].abs().max() == 0
    dec = SkillDecoder(D, A, Z, 128, 5, batch_norm=True)
    assert sum(isinstance(x, torch.nn.Linear) for x in dec.mlp.net) == 6  # 5 hidden + output
    assert dec(torch.randn(B, H, D), torch.randn(B, H, Z)).shape == (B, H, A)
    assert dec(torch.randn(B, D), torch.randn(B, Z)).shape == (B, A)
    prior = InverseSkillDynamics(D, Z, 128, 5, batch_norm=True)
    p_mu, p_log_std = prior(torch.randn(B, D), torch.randn(B, D))
    assert p_mu.shape == p_log_std.shape == (B, Z)


def test_gaussian_kl_hand_value():
    # KL(N(1, 1) || N(0, 1)) = 0.5; KL(N(0, e^2) || N(0, 1)) = (e^2 - 1)/2 - 1
    zero = torch.zeros(1)
    assert torch.allclose(gaussian_kl(torch.ones(1), zero, zero, zero), torch.tensor([0.5]))
    assert torch.allclose(gaussian_kl(zero, torch.ones(1), zero, zero), torch.tensor([(math.e**2 - 1) / 2 - 1]))
    assert gaussian_kl(zero, zero, zero, zero).item() == 0


def test_distance_nets():
    h = StateEncoder(D, 32, 128, 2)
    assert h(torch.randn(B, D)).shape == (B, 32)
    assert [m.out_features for m in h.mlp.net if isinstance(m, torch.nn.Linear)] == [128, 128, 32]
    critic = BilinearCritic(32)
    za, zp = torch.randn(B, 32), torch.randn(B, 32)
    logits = critic(za, zp)
    assert logits.shape == (B, B) and torch.allclose(logits, za @ zp.T)  # W starts at identity
