"""A small logistic regression, for the choices fitted offline from logged outcomes (which beam to say,
when to ask): a handful of weights, where a library model would add a dependency for nothing."""

from __future__ import annotations

import torch


def fit_logistic(x: torch.Tensor, y: torch.Tensor, decay: float, max_iter: int = 300) -> torch.Tensor:
    """Weights (bias last) of an L2-regularised logistic regression of ``y`` (N,) on ``x`` (N, F), by L-BFGS;
    the bias is not regularised."""
    x = torch.cat([x, torch.ones(len(x), 1)], 1)
    w = torch.zeros(x.shape[1], requires_grad=True)
    optimiser = torch.optim.LBFGS([w], max_iter=max_iter)

    def loss() -> torch.Tensor:
        optimiser.zero_grad()
        value = torch.nn.functional.binary_cross_entropy_with_logits(x @ w, y) + decay * (w[:-1] ** 2).sum()
        value.backward()
        return value

    optimiser.step(loss)
    return w.detach()
