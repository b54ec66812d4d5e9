"""A plain numpy forward pass written from the contract's words (index formula, GRU equations),
to check the JAX forward pass (model.forward) independently of jax.lax.conv's padding semantics."""

import numpy as np


def forward(layers, params, x):
    """x [T][40] -> logits [T][41]; inputs outside 0..T-1 are zeros."""
    x = np.asarray(x, np.float64)
    for layer, p in zip(layers, params):
        t = layer["type"]
        T = len(x)
        if t == "conv1d":
            k, d, r = layer["kernel"], layer["dilation"], layer["right"]
            w = np.asarray(p["weight"], np.float64)
            y = np.tile(np.asarray(p["bias"], np.float64), (T, 1))
            for j in range(k):
                src = np.arange(T) + r - (k - 1) * d + j * d
                ok = (src >= 0) & (src < T)
                y[ok] += x[src[ok]] @ w[:, :, j].T
            x = y
        elif t == "relu":
            x = np.maximum(x, 0.0)
        elif t == "layernorm":
            mu = x.mean(1, keepdims=True)
            var = ((x - mu) ** 2).mean(1, keepdims=True)
            x = (x - mu) / np.sqrt(var + 1e-5) * p["gain"] + p["bias"]
        elif t == "gru":
            H = layer["hidden"]
            wih, whh = np.asarray(p["w_ih"], np.float64), np.asarray(p["w_hh"], np.float64)
            bih, bhh = np.asarray(p["b_ih"], np.float64), np.asarray(p["b_hh"], np.float64)
            sig = lambda v: 1.0 / (1.0 + np.exp(-v))
            h = np.zeros(H)
            out = np.zeros((T, H))
            for i in range(T):
                a = wih @ x[i] + bih
                b = whh @ h + bhh
                r_ = sig(a[:H] + b[:H])
                z = sig(a[H:2 * H] + b[H:2 * H])
                n = np.tanh(a[2 * H:] + r_ * b[2 * H:])
                h = (1 - z) * n + z * h
                out[i] = h
            x = out
        elif t == "linear":
            x = x @ np.asarray(p["weight"], np.float64).T + p["bias"]
        else:
            raise ValueError(t)
    return x
