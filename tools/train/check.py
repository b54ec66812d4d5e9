"""Checks that need no training: the numpy front end equals librosa; a model file read back
equals what was written (SHA-256 checked) and JAX's forward pass equals the plain-numpy reference
(reference.py, written from the contract's words); the committed test vectors
(crates/acoustic/tests/data/*.vectors.json) are what the committed models
(models/acoustic/*.json) give now.  Usage: check.py [MODEL.json ...]  (default: models/acoustic)"""

import json
import sys
from pathlib import Path

import numpy as np

import export
import features
import reference

ROOT = export.ROOT
fail = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        fail.append(what)


y = export.love_samples()
ours = features.log_mel(y)
lib_path = Path("/tmp/xsheet-train-check-librosa.json")
lib = export.write_librosa(lib_path)
check(lib.shape == ours.shape and np.abs(lib - ours).max() < 1e-4,
      f"front end equals librosa on love.wav ({ours.shape[0]} frames, max |diff| {np.abs(lib - ours).max():.2e})")
committed = ROOT / "crates/acoustic/tests/data/love.librosa.json"
if committed.exists():
    c = np.array(json.loads(committed.read_text())["log_mel"])
    check(c.shape == ours.shape and np.abs(c - ours).max() < 1e-4, "committed love.librosa.json equals our front end")

models = [Path(p) for p in sys.argv[1:]] or sorted((ROOT / "models/acoustic").glob("*.json"))
for m in models:
    doc, layers, params = export.read_model(m)
    vec = ROOT / "crates/acoustic/tests/data" / f"{doc['name']}.vectors.json"
    inputs = ours
    if doc["front_end"].get("kind") == "whisper-encoder":
        # Encoder frames: the committed vectors' if there are any, else fixed random ones.
        inputs = (np.array(json.loads(vec.read_text())["features"], np.float32) if vec.exists()
                  else np.random.default_rng(0).normal(size=(50, doc["front_end"]["dim"])).astype(np.float32))
    x = (inputs - np.array(doc["mean"], np.float32)) / np.array(doc["std"], np.float32)
    import jax.numpy as jnp
    import model

    jl = np.asarray(model.forward(layers, params, jnp.asarray(x[None])))[0]
    rl = reference.forward(layers, params, x)
    d = np.abs(jl - rl).max()
    check(d < 1e-3, f"{m.name}: JAX forward equals the numpy reference (max |diff| {d:.2e})")
    if vec.exists():
        v = json.loads(vec.read_text())
        dv = np.abs(np.array(v["logits"]) - jl).max()
        check(v["weights_sha256"] == doc["weights_sha256"] and dv < 1e-3,
              f"{vec.name}: matches {m.name} (sha256, logits max |diff| {dv:.2e})")
sys.exit(1 if fail else 0)
