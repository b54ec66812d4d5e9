"""Features and frame labels of the clips make_data.py made, with augmented copies.

  featurize.py --data DIR --out FILE.npz [--copies 2] [--natural-copies 8] [--seed 1] [--jobs 2]

Each clip gives one 'clean' copy (level, faint noise floor) and --copies augmented ones
(--natural-copies for natural speech, which there is little of). Frame t's label is the phone
whose cut holds the frame's centre, (160 t + 200) / 16000 s (times scaled by the copy's tempo)."""

import argparse
import json
import multiprocessing as mp
import sys
from pathlib import Path

import numpy as np
import soundfile as sf

import augment
import features
import phones as phonetab

CLASSES = phonetab.classes()
INDEX = {p: i for i, p in enumerate(CLASSES)}
PAU = INDEX["pau"]


def frame_labels(cuts, n_frames, time_scale=1.0):
    starts = np.array([c["start"] for c in cuts]) * time_scale
    ends = np.array([c["end"] for c in cuts]) * time_scale
    ids = np.array([INDEX[c["phone"]] for c in cuts], dtype=np.int8)
    t = features.frame_centres(n_frames)
    k = np.searchsorted(starts, t, side="right") - 1
    lab = np.full(n_frames, PAU, dtype=np.int8)
    ok = (k >= 0) & (t < ends[np.clip(k, 0, len(ends) - 1)])
    lab[ok] = ids[k[ok]]
    return lab


def one(args):
    data, meta, copies, seed = args
    rng = np.random.default_rng(seed)
    x, sr = sf.read(str(Path(data) / "wav" / f"{meta['id']}.wav"), dtype="float32")
    if sr != 16000:
        raise RuntimeError(f"{meta['id']}: {sr} Hz")
    cuts = json.loads((Path(data) / "cuts" / f"{meta['id']}.json").read_text())["phones"]
    out = []
    for c in range(copies + 1):
        try:
            y, scale = augment.clean(x, rng) if c == 0 else augment.augment(x, rng)
        except RuntimeError as e:
            print(f"featurize: {meta['id']} copy {c}: {e}", file=sys.stderr)
            continue
        f = features.log_mel(y)
        if len(f) == 0:
            continue
        out.append((f.astype(np.float16), frame_labels(cuts, len(f), scale)))
    return meta["id"], meta["source"], out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--copies", type=int, default=2)
    ap.add_argument("--natural-copies", type=int, default=8)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    metas = [json.loads(l) for l in (Path(a.data) / "manifest.jsonl").read_text().splitlines() if l.strip()]
    natural = {"mfa", "ljspeech", "pocketsphinx"}
    jobs = [(a.data, m, a.natural_copies if m["source"] in natural else a.copies, a.seed * 100003 + i)
            for i, m in enumerate(metas)]
    feats, labs, offsets, src, ids = [], [], [0], [], []
    with mp.Pool(a.jobs) as pool:
        for cid, source, out in pool.imap(one, jobs, chunksize=4):
            for f, l in out:
                feats.append(f)
                labs.append(l)
                offsets.append(offsets[-1] + len(f))
                src.append(source)
                ids.append(cid)
    F = np.concatenate(feats)
    L = np.concatenate(labs)
    np.savez(a.out, feats=F, labels=L, offsets=np.array(offsets, np.int64), source=np.array(src), ids=np.array(ids))
    counts = np.bincount(L.astype(np.int64), minlength=41)
    print(f"featurize: {len(feats)} sequences, {len(F)} frames ({len(F) / 360000:.2f} h); "
          f"phones never seen: {[CLASSES[i] for i in range(41) if counts[i] == 0]}", file=sys.stderr)


if __name__ == "__main__":
    main()
