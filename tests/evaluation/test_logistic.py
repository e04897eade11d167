import torch

from hitlgrasp.evaluation.logistic import fit_logistic


def test_the_weights_follow_the_feature_that_decides_and_the_bias_the_base_rate():
    torch.manual_seed(0)
    x = torch.randn(500, 3)
    y = (x[:, 1] > 0.5).float()  # decided by feature 1 alone, and true less than half the time
    w = fit_logistic(x, y, 1e-3)
    assert w.shape == (4,)
    assert w[1] > 1.0 and abs(w[0]) < 0.5 * w[1] and abs(w[2]) < 0.5 * w[1]
    assert w[3] < 0  # the bias: most rows are false
    assert fit_logistic(x, y, 10.0)[1] < w[1]  # a stronger penalty keeps the weights smaller
