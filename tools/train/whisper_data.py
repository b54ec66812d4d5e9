"""Training data for the Whisper-probe design: Whisper tiny.en encoder frames of each clip (clean
copy and augmented copies), computed by xsheet's own streaming encoder (crates/whisper
encoder.rs, through the `whisper_features` example), so training sees exactly what inference
computes; labels per 20 ms encoder frame.

  whisper_data.py --data DIR --out FILE.npz --stream W,H,L,LAYERS
                  [--copies 1] [--copies-every 1] [--natural-copies 6] [--every 1] [--jobs 2] [--seed 7]
                  [--cuts cuts] [--work DIR]

Encoder frame k is centred on 0.02 k s; its label is the phone whose cut holds that time (cut
times scaled by the copy's tempo). The cuts are DIR/cuts/ID.json, or with --cuts NAME
DIR/NAME/ID.json where that exists (for example cuts-sync: the synthetic clips relabelled by the
offline aligner, as `xsheet sync` labels speech), else DIR/cuts/ID.json. --work is the folder of
the augmented copies and their encoder frames (default: --out without its suffix), so one set of
frames can be labelled twice. The feature binary is XSHEET_WHISPER_FEATURES, else
target/release/examples/whisper_features (built if missing)."""

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import soundfile as sf

import augment
import make_data
import phones as phonetab

CLASSES = phonetab.classes()
INDEX = {p: i for i, p in enumerate(CLASSES)}
PAU = INDEX["pau"]
NATURAL = {"mfa", "ljspeech", "pocketsphinx"}
DIM = 384


def labels_at(cuts, n, time_scale=1.0, step=0.02):
    """The phone at 0.02 k s for k = 0..n-1 (pau outside every cut)."""
    starts = np.array([c["start"] for c in cuts]) * time_scale
    ends = np.array([c["end"] for c in cuts]) * time_scale
    ids = np.array([INDEX[c["phone"]] for c in cuts], dtype=np.int8)
    t = np.arange(n) * step
    k = np.searchsorted(starts, t, side="right") - 1
    lab = np.full(n, PAU, dtype=np.int8)
    ok = (k >= 0) & (t < ends[np.clip(k, 0, len(ends) - 1)])
    lab[ok] = ids[k[ok]]
    return lab


def features_bin():
    """XSHEET_WHISPER_FEATURES, else the release build of the example (built if missing)."""
    env = os.environ.get("XSHEET_WHISPER_FEATURES")
    if env:
        return env
    b = make_data.ROOT / "target/release/examples/whisper_features"
    if not b.exists():
        subprocess.run(["cargo", "build", "-q", "--release", "-p", "xsheet-acoustic", "--example",
                        "whisper_features"], cwd=make_data.ROOT, check=True)
    return str(b)


def run_encoder(stream, wavs, out_dir, jobs):
    """Encoder frames of every wav into out_dir/NAME.f32 (jobs processes, one thread each)."""
    w, h, l, layers = stream
    binary = features_bin()
    shards = [wavs[i::jobs] for i in range(jobs)]
    procs = []
    for s in shards:
        if not s:
            continue
        lst = tempfile.NamedTemporaryFile("w", suffix=".txt", delete=False)
        lst.write("\n".join(str(p) for p in s))
        lst.close()
        procs.append(subprocess.Popen(
            f"xargs -a {lst.name} -d '\\n' {binary} {w} {h} {l} {layers} {out_dir}",
            shell=True, stdout=subprocess.PIPE, text=True))
    rates = []
    for p in procs:
        out, _ = p.communicate()
        if p.returncode != 0:
            raise RuntimeError(f"whisper_features failed ({p.returncode})")
        rates.append(out.strip())
    return rates


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--stream", required=True, help="window,hop,lookahead,layers (mel frames)")
    ap.add_argument("--copies", type=int, default=1)
    ap.add_argument("--copies-every", type=int, default=1,
                    help="synthetic clips get --copies augmented copies only if their index is a multiple of this")
    ap.add_argument("--natural-copies", type=int, default=6)
    ap.add_argument("--every", type=int, default=1)
    ap.add_argument("--limit", type=int)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--cuts", default="cuts", help="the cut folder under --data to label from")
    ap.add_argument("--work", help="the copies' folder (default: --out without its suffix)")
    a = ap.parse_args()
    stream = tuple(int(v) for v in a.stream.split(","))
    data = Path(a.data)
    metas = [json.loads(l) for l in (data / "manifest.jsonl").read_text().splitlines() if l.strip()]
    metas = metas[:: a.every][: a.limit]
    work = Path(a.work) if a.work else Path(a.out).with_suffix("")
    wav_dir, feat_dir = work / "wav", work / "f32"
    wav_dir.mkdir(parents=True, exist_ok=True)
    feat_dir.mkdir(parents=True, exist_ok=True)
    items = []  # (name, source, cuts, scale)
    fallback = []  # clips with no cut file in --cuts: labelled from cuts/
    for i, m in enumerate(metas):
        rng = np.random.default_rng(a.seed * 100003 + i)
        x, sr = sf.read(str(data / "wav" / f"{m['id']}.wav"), dtype="float32")
        if sr != 16000:
            raise RuntimeError(f"{m['id']}: {sr} Hz")
        cut_file = data / a.cuts / f"{m['id']}.json"
        if not cut_file.exists():
            cut_file = data / "cuts" / f"{m['id']}.json"
            if a.cuts != "cuts":
                fallback.append(m["id"])
        cuts = json.loads(cut_file.read_text())["phones"]
        copies = (a.natural_copies if m["source"] in NATURAL
                  else a.copies if i % a.copies_every == 0 else 0)
        for c in range(copies + 1):
            name = f"{m['id']}~{c}"
            try:
                y, scale = augment.clean(x, rng) if c == 0 else augment.augment(x, rng)
            except RuntimeError as e:
                print(f"whisper_data: {m['id']} copy {c}: {e}", file=sys.stderr)
                continue
            sf.write(str(wav_dir / f"{name}.wav"), y, 16000, subtype="FLOAT")
            items.append((name, m["source"], cuts, scale))
    if fallback:
        print(f"whisper_data: {len(fallback)} clips have no cuts in {a.cuts}/ and are labelled "
              f"from cuts/ instead (first: {', '.join(fallback[:5])})", file=sys.stderr)
    todo = [wav_dir / f"{n}.wav" for n, *_ in items if not (feat_dir / f"{n}.f32").exists()]
    print(f"whisper_data: {len(items)} copies of {len(metas)} clips; encoding {len(todo)}",
          file=sys.stderr, flush=True)
    for r in run_encoder(stream, todo, feat_dir, a.jobs) if todo else []:
        print(f"whisper_data: {r}", file=sys.stderr)
    feats, labs, offsets, src, ids = [], [], [0], [], []
    for name, source, cuts, scale in items:
        f = np.fromfile(feat_dir / f"{name}.f32", dtype="<f4").reshape(-1, DIM)
        if len(f) == 0:
            continue
        feats.append(f.astype(np.float16))
        labs.append(labels_at(cuts, len(f), scale))
        offsets.append(offsets[-1] + len(f))
        src.append(source)
        ids.append(name.split("~")[0])
    F, L = np.concatenate(feats), np.concatenate(labs)
    np.savez(a.out, feats=F, labels=L, offsets=np.array(offsets, np.int64), source=np.array(src),
             ids=np.array(ids), stream=np.array(stream))
    print(f"whisper_data: {len(feats)} sequences, {len(F)} frames of 20 ms ({len(F) / 180000:.2f} h)",
          file=sys.stderr)


if __name__ == "__main__":
    main()
