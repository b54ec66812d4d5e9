"""Trains one design on featurize.py's output and exports it (xsheet-acoustic-1).

  train.py --feats FILE.npz --design tdnn|gru|probe --name NAME --out DIR [--steps N] [--tiny]
           [--batch 16] [--chunk 400] [--lr 2e-3] [--max-minutes M] [--seed 0]

Batches: each epoch the sequences are shuffled and joined into one stream, cut into chunks of
--chunk frames (so the GRU also learns across clip boundaries, as it runs in a live stream).
Adam(W) with warm-up and cosine decay, gradient clipping at 1. 2% of the clips (by clip id) are
held out and scored at the end (the same distribution as training, not timit-dev)."""

import argparse
import json
import os
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import optax

import export
import model


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--feats", required=True)
    ap.add_argument("--design", required=True, choices=["tdnn", "gru", "probe", "probe-gru", "probe-conv"])
    ap.add_argument("--name", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--batch", type=int, default=16)
    ap.add_argument("--chunk", type=int, default=400)
    ap.add_argument("--lr", type=float, default=2e-3)
    ap.add_argument("--max-minutes", type=float, default=None, help="stop early (said) after this long")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--tiny", action="store_true", help="the tiny design sizes (CI)")
    ap.add_argument("--decoder", help="decoder settings the model file carries: lag=F,min=F,penalty=X,scale=X")
    a = ap.parse_args()
    t0 = time.time()

    d = np.load(a.feats)
    feats, labels, offsets, ids, source = d["feats"], d["labels"], d["offsets"], d["ids"], d["source"]
    rng = np.random.default_rng(a.seed)
    uniq = np.unique(ids)
    held = set(rng.choice(uniq, size=max(1, len(uniq) // 50), replace=False).tolist())
    seqs = [(offsets[i], offsets[i + 1]) for i in range(len(offsets) - 1)]
    train_seqs = [s for s, cid in zip(seqs, ids) if cid not in held]
    held_seqs = [s for s, cid in zip(seqs, ids) if cid in held]
    tr_idx = np.concatenate([np.arange(s, e) for s, e in train_seqs])
    mean = feats[tr_idx].astype(np.float64).mean(0)
    std = feats[tr_idx].astype(np.float64).std(0) + 1e-3
    X = ((feats.astype(np.float32) - mean.astype(np.float32)) / std.astype(np.float32)).astype(np.float32)
    n_train_frames = int(sum(e - s for s, e in train_seqs))
    print(f"train: {len(train_seqs)} sequences, {n_train_frames} frames ({n_train_frames / 360000:.2f} h); "
          f"held out {len(held)} clips", file=sys.stderr, flush=True)

    layers = model.design(a.design, tiny=a.tiny)
    params = model.init(layers, jax.random.PRNGKey(a.seed))
    n_params = model.n_params(params)
    print(f"train: {a.design}: {n_params} params, right context {model.right_context(layers)}", file=sys.stderr)
    sched = optax.warmup_cosine_decay_schedule(0.0, a.lr, min(300, a.steps // 10 + 1), a.steps, a.lr * 0.02)
    opt = optax.chain(optax.clip_by_global_norm(1.0), optax.adamw(sched, weight_decay=1e-4))
    opt_state = opt.init(params)

    def loss_fn(p, x, y):
        lg = model.forward(layers, p, x)
        l = optax.softmax_cross_entropy_with_integer_labels(lg, y).mean()
        return l, (jnp.argmax(lg, -1) == y).mean()

    @jax.jit
    def step(p, s, x, y):
        (l, acc), g = jax.value_and_grad(loss_fn, has_aux=True)(p, x, y)
        u, s = opt.update(g, s, p)
        return optax.apply_updates(p, u), s, l, acc

    def epoch_chunks():
        order = rng.permutation(len(train_seqs))
        idx = np.concatenate([np.arange(*train_seqs[i]) for i in order])
        n = len(idx) // a.chunk
        ch = idx[: n * a.chunk].reshape(n, a.chunk)
        return ch[rng.permutation(n)]

    chunks, ci, epoch = epoch_chunks(), 0, 0
    done, stopped_early, log = 0, False, []
    run_l, run_a = [], []
    while done < a.steps:
        if ci + a.batch > len(chunks):
            chunks, ci, epoch = epoch_chunks(), 0, epoch + 1
        b = chunks[ci: ci + a.batch]
        ci += a.batch
        params, opt_state, l, acc = step(params, opt_state, jnp.asarray(X[b]), jnp.asarray(labels[b].astype(np.int32)))
        done += 1
        run_l.append(float(l))
        run_a.append(float(acc))
        if done % 50 == 0 or done == a.steps:
            el = time.time() - t0
            msg = f"step {done}/{a.steps} epoch {epoch} loss {np.mean(run_l):.3f} acc {np.mean(run_a):.3f} {el / 60:.1f} min"
            print(msg, file=sys.stderr, flush=True)
            log.append({"step": done, "loss": round(float(np.mean(run_l)), 4), "acc": round(float(np.mean(run_a)), 4),
                        "minutes": round(el / 60, 2)})
            run_l, run_a = [], []
        if a.max_minutes is not None and time.time() - t0 > a.max_minutes * 60:
            print(f"train: stopped early at step {done} of {a.steps}: --max-minutes {a.max_minutes} reached",
                  file=sys.stderr)
            stopped_early = True
            break

    # Held-out clips: whole sequences, as the model runs on them.
    fwd = jax.jit(lambda p, x: model.forward(layers, p, x))
    correct = total = 0
    for s, e in held_seqs:
        lg = np.asarray(fwd(params, jnp.asarray(X[None, s:e])))[0]
        correct += int((lg.argmax(-1) == labels[s:e]).sum())
        total += e - s
    held_acc = correct / max(1, total)
    minutes = (time.time() - t0) / 60
    print(f"train: held-out frame accuracy {held_acc:.3f} ({total} frames); {minutes:.1f} min", file=sys.stderr)

    srcs, counts = np.unique(source, return_counts=True)
    trained = {
        "design": a.design, "tiny": a.tiny, "steps": done, "steps_planned": a.steps, "stopped_early": stopped_early,
        "batch": a.batch, "chunk_frames": a.chunk, "lr": a.lr, "seed": a.seed, "epochs_started": epoch + 1,
        "train_frames": n_train_frames, "train_sequences_by_source": {str(k): int(v) for k, v in zip(srcs, counts)},
        "held_out_clips": len(held), "held_out_frame_accuracy": round(held_acc, 4),
        "wall_minutes": round(minutes, 1), "framework": f"jax {jax.__version__}, optax {optax.__version__}, CPU",
        "threads": os.environ.get("XLA_FLAGS", ""), "log": log,
    }
    front_end = None
    if "stream" in d.files:
        w, h, l, n_layers = (int(v) for v in d["stream"])
        front_end = {"kind": "whisper-encoder", "model": "tiny.en", "window": w, "hop": h,
                     "lookahead": l, "layers": n_layers, "dim": int(feats.shape[1])}
        trained["front_end_note"] = ("Whisper tiny.en encoder frames (20 ms) on a sliding window, "
                                     "computed by crates/whisper's encoder (whisper_data.py)")
    decoder = None
    if a.decoder:
        decoder = {}
        for kv in a.decoder.split(","):
            k, v = kv.split("=")
            decoder[k] = int(v) if k in ("lag", "min") else float(v)
    export.write_model(a.out, a.name, layers, params, mean, std, trained, front_end=front_end, decoder=decoder)
    print(f"train: wrote {Path(a.out) / (a.name + '.json')}", file=sys.stderr)


if __name__ == "__main__":
    main()
