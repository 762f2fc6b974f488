"""The multi-layer perceptron every component builds on."""

from __future__ import annotations

from torch import Tensor, nn

ACTIVATIONS = {"relu": nn.ReLU, "leaky_relu": lambda: nn.LeakyReLU(0.2), "tanh": nn.Tanh}


class MLP(nn.Module):
    """in_dim -> n_hidden x (Linear(hidden) [-> BatchNorm1d] -> act) -> Linear(out_dim) [-> out_act].

    Args:
        in_dim, out_dim: input and output widths.
        hidden: units per hidden layer; n_hidden: number of hidden layers (0 = one Linear).
        activation: 'relu' | 'leaky_relu' (slope 0.2, as FIST) | 'tanh'.
        batch_norm: BatchNorm1d after each hidden Linear (FIST's skill decoder and q_psi).
        out_activation: None (linear) | 'tanh' | 'sigmoid'.
        xavier: xavier-normal init of the Linear weights (FIST), else PyTorch's default.
    Input (..., in_dim) -> output (..., out_dim); with batch_norm the input must be (B, in_dim).
    """

    def __init__(
        self,
        in_dim: int,
        out_dim: int,
        hidden: int,
        n_hidden: int,
        activation: str = "relu",
        batch_norm: bool = False,
        out_activation: str | None = None,
        xavier: bool = False,
    ):
        super().__init__()
        layers: list[nn.Module] = []
        width = in_dim
        for _ in range(n_hidden):
            layers.append(nn.Linear(width, hidden))
            if batch_norm:
                layers.append(nn.BatchNorm1d(hidden))
            layers.append(ACTIVATIONS[activation]())
            width = hidden
        layers.append(nn.Linear(width, out_dim))
        if out_activation == "tanh":
            layers.append(nn.Tanh())
        elif out_activation == "sigmoid":
            layers.append(nn.Sigmoid())
        elif out_activation is not None:
            raise ValueError(f"unknown out_activation {out_activation!r}")
        self.net = nn.Sequential(*layers)
        if xavier:
            for m in self.net:
                if isinstance(m, nn.Linear):
                    nn.init.xavier_normal_(m.weight)
                    nn.init.zeros_(m.bias)

    def forward(self, x: Tensor) -> Tensor:
        return self.net(x)
