"""Writes a model in the xsheet-acoustic-1 format (NAME.json + NAME.bin, SHA-256 of the .bin in
the json) and its test vectors (NAME.vectors.json: log-mel features and logits of the first 2 s of
fixtures/love.wav), and librosa's log-mel of the same samples (love.librosa.json)."""

import hashlib
import json
from pathlib import Path

import numpy as np

import features
import model
import phones

ROOT = Path(__file__).resolve().parents[2]


def write_model(out_dir, name, layers, params, mean, std, trained, front_end=None, decoder=None):
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    chunks, offset, jlayers = [], 0, []
    for layer, p in zip(layers, params):
        jl = dict(layer)
        jp = {}
        for pname in model.param_shapes(layer):
            a = np.asarray(p[pname], dtype="<f4")
            jp[pname] = {"offset": offset, "shape": list(a.shape)}
            chunks.append(a.ravel())
            offset += a.size
        jl["params"] = jp
        jlayers.append(jl)
    blob = (np.concatenate(chunks) if chunks else np.zeros(0, "<f4")).astype("<f4").tobytes()
    (out_dir / f"{name}.bin").write_bytes(blob)
    doc = {
        "format": "xsheet-acoustic-1",
        "name": name,
        "classes": phones.classes(),
        "front_end": front_end or features.FRONT_END,
        "mean": [float(v) for v in mean],
        "std": [float(v) for v in std],
        "right_context": model.right_context(layers),
        "layers": jlayers,
        "weights_file": f"{name}.bin",
        "weights_sha256": hashlib.sha256(blob).hexdigest(),
        "n_params": offset,
        "trained": trained,
    }
    if decoder:
        doc["decoder"] = decoder
    (out_dir / f"{name}.json").write_text(json.dumps(doc, indent=1) + "\n")
    return doc


def read_model(json_path):
    """Reads a model file back (checks the SHA-256): (doc, layers, params as numpy)."""
    json_path = Path(json_path)
    doc = json.loads(json_path.read_text())
    blob = (json_path.parent / doc["weights_file"]).read_bytes()
    if hashlib.sha256(blob).hexdigest() != doc["weights_sha256"]:
        raise RuntimeError(f"{json_path}: weights_sha256 does not match {doc['weights_file']}")
    w = np.frombuffer(blob, dtype="<f4")
    layers, params = [], []
    for jl in doc["layers"]:
        layer = {k: v for k, v in jl.items() if k != "params"}
        p = {}
        for pname, ref in jl.get("params", {}).items():
            n = int(np.prod(ref["shape"]))
            p[pname] = w[ref["offset"]: ref["offset"] + n].reshape(ref["shape"])
        layers.append(layer)
        params.append(p)
    return doc, layers, params


def love_samples():
    import soundfile as sf

    y, sr = sf.read(str(ROOT / "fixtures/love.wav"), dtype="float32")
    if sr != 16000 or y.ndim != 1:
        raise RuntimeError("fixtures/love.wav is not 16 kHz mono")
    return y[: 2 * sr]


def write_vectors(json_path, out_path):
    """Features (before normalisation) and logits of all full frames of love.wav's first 2 s."""
    import jax.numpy as jnp

    doc, layers, params = read_model(json_path)
    y = love_samples()
    fe = doc["front_end"]
    if fe.get("kind") == "whisper-encoder":
        return write_whisper_vectors(doc, layers, params, out_path)
    feats = features.log_mel(y)
    x = (feats - np.asarray(doc["mean"], np.float32)) / np.asarray(doc["std"], np.float32)
    logits = np.asarray(model.forward(layers, params, jnp.asarray(x[None])))[0]
    n = len(feats)
    vec = {
        "model": doc["name"],
        "weights_sha256": doc["weights_sha256"],
        "audio": "fixtures/love.wav, first 2.0 s (the whole file: 15601 samples, 16 kHz mono, read as int16/32768)",
        "samples": int(len(y)),
        "frames": int(n),
        "right_context": doc["right_context"],
        "note": "features: log-mel before normalisation, all full frames 0..frames-1; logits: the "
                "same frames, by JAX over the whole clip, every conv1d zero-padding its input "
                "sequence (left (kernel-1)*dilation - right, right `right`), so the last "
                "right_context frames see zeros past the end",
        "features": np.round(feats[:n].astype(np.float64), 6).tolist(),
        "logits": np.round(logits[:n].astype(np.float64), 6).tolist(),
    }
    Path(out_path).parent.mkdir(parents=True, exist_ok=True)
    Path(out_path).write_text(json.dumps(vec) + "\n")


def write_whisper_vectors(doc, layers, params, out_path):
    """A Whisper-probe model: the encoder frames of the whole of love.wav, as crates/whisper's
    streaming encoder gives them (the `whisper_features` example), and the JAX head's logits."""
    import subprocess
    import tempfile

    import jax.numpy as jnp

    import whisper_data

    fe = doc["front_end"]
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([whisper_data.features_bin(), str(fe["window"]), str(fe["hop"]), str(fe["lookahead"]),
                        str(fe["layers"]), tmp, str(ROOT / "fixtures/love.wav")], check=True,
                       stdout=subprocess.DEVNULL)
        feats = np.fromfile(Path(tmp) / "love.f32", dtype="<f4").reshape(-1, fe["dim"])
    x = (feats - np.asarray(doc["mean"], np.float32)) / np.asarray(doc["std"], np.float32)
    logits = np.asarray(model.forward(layers, params, jnp.asarray(x[None])))[0]
    vec = {
        "model": doc["name"],
        "weights_sha256": doc["weights_sha256"],
        "audio": "fixtures/love.wav, the whole file (15601 samples, 16 kHz mono), streamed and finished",
        "front_end": fe,
        "frames": int(len(feats)),
        "right_context": doc["right_context"],
        "note": "features: Whisper tiny.en encoder frames (20 ms) from crates/whisper's streaming encoder "
                "with the installed q8_0 model; logits: the head, by JAX, on those frames",
        "features": np.round(feats.astype(np.float64), 6).tolist(),
        "logits": np.round(logits.astype(np.float64), 6).tolist(),
    }
    Path(out_path).parent.mkdir(parents=True, exist_ok=True)
    Path(out_path).write_text(json.dumps(vec) + "\n")


def write_librosa(out_path):
    """librosa's log-mel of the same samples. librosa with center=False frames n_fft (512) samples
    and centres the 400-sample window in them (offset 56), so its frame t covers samples
    [160 t + 56, 160 t + 456): 56 zeros are put before the samples so that its frame t is the
    contract's frame t, and 56 after them so that the last full frame is there too (they fall in
    the zero part of the padded window). The power spectrum does not depend on where the window sits in the FFT
    frame (a circular shift), so the values are comparable one to one."""
    import librosa

    y = love_samples()
    yp = np.concatenate([np.zeros(56, np.float32), y, np.zeros(56, np.float32)])
    m = librosa.feature.melspectrogram(
        y=yp, sr=16000, n_fft=512, hop_length=160, win_length=400, window="hann", center=False,
        power=2.0, n_mels=40, fmin=20, fmax=7600, htk=True, norm=None,
    )
    lm = np.log(np.maximum(m, 1e-10)).T
    doc = {
        "reference": f"librosa {librosa.__version__} feature.melspectrogram(y, sr=16000, n_fft=512, "
                     "hop_length=160, win_length=400, window='hann', center=False, power=2.0, "
                     "n_mels=40, fmin=20, fmax=7600, htk=True, norm=None), then ln(max(., 1e-10))",
        "audio": "fixtures/love.wav, first 2.0 s (the whole file), 16 kHz mono",
        "alignment": "56 zero samples prepended and appended, so librosa's frame t covers samples [160 t, 160 t + 400) "
                     "of the file (librosa centres the 400-sample window in its 512-sample frame)",
        "frames": int(len(lm)),
        "log_mel": np.round(lm.astype(np.float64), 6).tolist(),
    }
    Path(out_path).write_text(json.dumps(doc) + "\n")
    return lm
