"""Random-init models of both designs in the exact file format, plus their test vectors: for
testing the Rust inference against JAX before training ends.  Usage: random_init.py OUT_DIR"""

import sys
from pathlib import Path

import jax
import numpy as np

import export
import model

out = Path(sys.argv[1])
for i, name in enumerate(["tdnn", "gru"]):
    layers = model.design(name)
    params = model.init(layers, jax.random.PRNGKey(100 + i))
    rng = np.random.default_rng(i)
    mean = rng.normal(-8.0, 2.0, 40)
    std = rng.uniform(1.5, 3.0, 40)
    doc = export.write_model(out, f"random-{name}", layers, params, mean, std,
                             {"note": "random init (seed 100+i), random mean/std: test of the format only"})
    export.write_vectors(out / f"random-{name}.json", out / f"random-{name}.vectors.json")
    print(name, doc["n_params"], "params, right context", doc["right_context"])
export.write_librosa(out / "love.librosa.json")
