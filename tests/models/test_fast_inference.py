from collections import OrderedDict

import torch
from torch import nn

from hitlgrasp.models.fast_inference import FastInference


class TwoMaps(nn.Module):
    """Convolution, batch norm and ReLU twice, returning both maps by stride as the backbones do."""

    def __init__(self):
        super().__init__()
        self.first = nn.Sequential(nn.Conv2d(3, 8, 3, padding=1, bias=False), nn.BatchNorm2d(8), nn.ReLU())
        self.second = nn.Sequential(nn.Conv2d(8, 8, 3, 2, padding=1, bias=False), nn.BatchNorm2d(8), nn.ReLU())

    def forward(self, x):
        a = self.first(x)
        return OrderedDict([("4", a), ("8", self.second(a))])


def _trained() -> TwoMaps:
    torch.manual_seed(0)
    net = TwoMaps()
    for _ in range(3):  # running statistics away from their start
        net(torch.rand(2, 3, 16, 20))
    return net.eval()


def test_eval_outputs_match_the_network_in_the_default_layout():
    net, x = _trained(), torch.rand(1, 3, 16, 20)
    fast = FastInference(net)
    with torch.no_grad():
        reference, out = net(x), fast(x)
    assert list(out) == ["4", "8"]
    for key in out:
        assert out[key].is_contiguous() and torch.allclose(out[key], reference[key], atol=1e-5)
    assert not any(isinstance(m, nn.BatchNorm2d) for m in fast._copy[1].modules())  # folded
    assert isinstance(net.first[1], nn.BatchNorm2d)  # the network itself is untouched


def test_a_changed_weight_is_folded_again():
    net, x = _trained(), torch.rand(1, 3, 16, 20)
    fast = FastInference(net)
    with torch.no_grad():
        before = fast(x)["8"]
        net.second[0].weight.mul_(2.0)
        after = fast(x)["8"]
        assert torch.allclose(after, net(x)["8"], atol=1e-5)
    assert not torch.allclose(before, after, atol=1e-4)


def test_training_and_gradients_go_through_the_network_itself():
    net = _trained()
    fast = FastInference(net)
    net.train()
    fast(torch.rand(2, 3, 16, 20))["8"].sum().backward()  # batch statistics, and gradients reach the weights
    assert net.first[0].weight.grad is not None and fast._copy is None
    net.eval()
    net.zero_grad()
    fast(torch.rand(1, 3, 16, 20))["8"].sum().backward()  # eval mode, but the weights still want gradients
    assert net.first[0].weight.grad is not None and fast._copy is None


class Branching(nn.Module):
    """Control flow on a tensor's values, which torch.fx cannot trace."""

    def __init__(self):
        super().__init__()
        self.conv = nn.Conv2d(3, 4, 3, padding=1)

    def forward(self, x):
        return self.conv(x) if x.mean() > 0.5 else -self.conv(x)


def test_a_network_that_cannot_be_traced_runs_as_it_is():
    net = Branching().eval()
    fast = FastInference(net)
    x = torch.rand(1, 3, 8, 8)
    with torch.no_grad():
        assert torch.equal(fast(x), net(x)) and fast._copy[1] is None


def test_a_network_first_built_under_inference_mode_runs_there_and_after():
    x = torch.rand(1, 3, 16, 20)
    with torch.inference_mode():  # a user's context in which the weights are first loaded
        net = _trained()
        fast = FastInference(net)
        inside = fast(x)["8"]
    with torch.no_grad():
        assert torch.allclose(fast(x)["8"], inside, atol=1e-6)
