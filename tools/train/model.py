"""The two network designs, as lists of layers in the exact form of the model file
(xsheet-acoustic-1, docs/ACOUSTIC.md), with a JAX forward pass over [B][T][F] batches.

conv1d: output at frame t uses inputs t + right - (kernel-1)*dilation + j*dilation, j = 0..kernel-1;
frames before the start are zeros (and, in training over a whole sequence, frames after its end).
"""

import jax
import jax.numpy as jnp
import numpy as np

N_CLASSES = 41
N_MELS = 40
WHISPER_DIM = 384


def design(name, tiny=False):
    """The layer specs (no params) of a design. 'tdnn': a causal dilated conv stack, right context
    3. 'gru': a conv with right context 3, then a unidirectional GRU."""
    if name == "tdnn":
        c = 64 if tiny else 256
        specs = [
            ("conv1d", dict(kernel=5, dilation=1, right=2), c),
            ("conv1d", dict(kernel=3, dilation=2, right=1), c),
            ("conv1d", dict(kernel=3, dilation=4, right=0), c),
            ("conv1d", dict(kernel=3, dilation=8, right=0), c),
            ("conv1d", dict(kernel=3, dilation=16, right=0), c),
        ]
        layers, d = [], N_MELS
        for _, kw, out in specs:
            layers.append({"type": "conv1d", "in": d, "out": out, **kw})
            layers.append({"type": "relu"})
            layers.append({"type": "layernorm", "dim": out})
            d = out
        layers.append({"type": "linear", "in": d, "out": N_CLASSES})
        return layers
    if name == "gru":
        c, h = (64, 64) if tiny else (192, 320)
        return [
            {"type": "conv1d", "in": N_MELS, "out": c, "kernel": 7, "dilation": 1, "right": 3},
            {"type": "relu"},
            {"type": "layernorm", "dim": c},
            {"type": "gru", "in": c, "hidden": h},
            {"type": "linear", "in": h, "out": N_CLASSES},
        ]
    if name == "probe":
        # Over Whisper tiny.en's encoder frames (whisper_data.py): one hidden layer, per frame
        # (the encoder has already looked across the window).
        h = 32 if tiny else 256
        return [
            {"type": "linear", "in": WHISPER_DIM, "out": h},
            {"type": "relu"},
            {"type": "linear", "in": h, "out": N_CLASSES},
        ]
    if name == "probe-gru":
        # The probe's hidden layer, then a GRU over the encoder frames: the frames settled in
        # earlier windows, each already heard by the encoder, give a longer past than the window
        # (no lookahead: the GRU is causal).
        h = 32 if tiny else 256
        return [
            {"type": "linear", "in": WHISPER_DIM, "out": h},
            {"type": "relu"},
            {"type": "layernorm", "dim": h},
            {"type": "gru", "in": h, "hidden": h},
            {"type": "linear", "in": h, "out": N_CLASSES},
        ]
    if name == "probe-conv":
        # The probe's hidden layer, then a causal conv over the last 5 encoder frames (100 ms).
        h = 32 if tiny else 256
        return [
            {"type": "linear", "in": WHISPER_DIM, "out": h},
            {"type": "relu"},
            {"type": "conv1d", "in": h, "out": h, "kernel": 5, "dilation": 1, "right": 0},
            {"type": "relu"},
            {"type": "layernorm", "dim": h},
            {"type": "linear", "in": h, "out": N_CLASSES},
        ]
    raise ValueError(f"unknown design {name!r} (tdnn, gru, probe, probe-gru or probe-conv)")


def right_context(layers):
    return sum(l.get("right", 0) for l in layers)


def param_shapes(layer):
    t = layer["type"]
    if t == "conv1d":
        return {"weight": (layer["out"], layer["in"], layer["kernel"]), "bias": (layer["out"],)}
    if t == "layernorm":
        return {"gain": (layer["dim"],), "bias": (layer["dim"],)}
    if t == "gru":
        h, i = layer["hidden"], layer["in"]
        return {"w_ih": (3 * h, i), "w_hh": (3 * h, h), "b_ih": (3 * h,), "b_hh": (3 * h,)}
    if t == "linear":
        return {"weight": (layer["out"], layer["in"]), "bias": (layer["out"],)}
    if t == "relu":
        return {}
    raise ValueError(f"unknown layer type {t!r}")


def init(layers, key):
    """PyTorch-style uniform(-1/sqrt(fan_in), 1/sqrt(fan_in)) init; layernorm gain 1, bias 0."""
    params = []
    for layer in layers:
        p = {}
        for name, shape in param_shapes(layer).items():
            key, sub = jax.random.split(key)
            if layer["type"] == "layernorm":
                p[name] = jnp.ones(shape) if name == "gain" else jnp.zeros(shape)
                continue
            if layer["type"] == "conv1d":
                fan = layer["in"] * layer["kernel"]
            elif layer["type"] == "gru":
                fan = layer["hidden"]
            else:
                fan = layer["in"]
            b = 1.0 / np.sqrt(fan)
            p[name] = jax.random.uniform(sub, shape, minval=-b, maxval=b)
        params.append(p)
    return params


def n_params(params):
    return int(sum(np.prod(v.shape) for p in params for v in p.values()))


def _gru(layer, p, x):
    h_dim = layer["hidden"]
    xi = x @ p["w_ih"].T + p["b_ih"]  # [B][T][3H]

    def step(h, xt):
        hh = h @ p["w_hh"].T + p["b_hh"]
        r = jax.nn.sigmoid(xt[:, :h_dim] + hh[:, :h_dim])
        z = jax.nn.sigmoid(xt[:, h_dim:2 * h_dim] + hh[:, h_dim:2 * h_dim])
        n = jnp.tanh(xt[:, 2 * h_dim:] + r * hh[:, 2 * h_dim:])
        h = (1.0 - z) * n + z * h
        return h, h

    h0 = jnp.zeros((x.shape[0], h_dim), x.dtype)
    _, hs = jax.lax.scan(step, h0, jnp.swapaxes(xi, 0, 1))
    return jnp.swapaxes(hs, 0, 1)


def forward(layers, params, x):
    """x [B][T][40] normalised features -> logits [B][T][41] (the last `right_context` frames see
    zeros past the end)."""
    for layer, p in zip(layers, params):
        t = layer["type"]
        if t == "conv1d":
            k, d, r = layer["kernel"], layer["dilation"], layer["right"]
            left = (k - 1) * d - r
            x = jax.lax.conv_general_dilated(
                x, p["weight"], window_strides=(1,), padding=[(left, r)], rhs_dilation=(d,),
                dimension_numbers=("NWC", "OIW", "NWC"),
            ) + p["bias"]
        elif t == "relu":
            x = jax.nn.relu(x)
        elif t == "layernorm":
            mu = x.mean(-1, keepdims=True)
            var = ((x - mu) ** 2).mean(-1, keepdims=True)
            x = (x - mu) / jnp.sqrt(var + 1e-5) * p["gain"] + p["bias"]
        elif t == "gru":
            x = _gru(layer, p, x)
        elif t == "linear":
            x = x @ p["weight"].T + p["bias"]
    return x
