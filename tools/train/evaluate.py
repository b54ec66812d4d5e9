"""Frame accuracy of exported models on timit-dev (measurement only: never trained or tuned on).

  evaluate.py MODEL.json [MODEL.json ...] [--corpus ../shared/corpora/timit-dev] [--json OUT]

Per frame (10 ms, labelled at its centre) the hand-labelled TIMIT phone, read into the internal set
by `xsheet cuts --convert` (the project's TIMIT table), against the model's arg-max phone:
- phone accuracy: the same phone;
- keyframe-class accuracy: the same keyframe under crates/core/src/keymap.rs's default table
  (a diphthong's first key, an allophone's `elsewhere` key: word position is not known per frame);
  also with the keyframe chosen by the phone posteriors summed per keyframe.
Every frame counts, leading/trailing silence included. Utterances are run whole, their normalised
features zero-padded at the end to a multiple of 256 frames (one compiled shape per length bucket),
so the last R frames of an utterance see zeros past its end (TIMIT ends in silence, h#)."""

import argparse
import json
import subprocess
import sys
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import soundfile as sf

import export
import features
import featurize
import make_data
import model
import phones as phonetab


def load_corpus(corpus, xsheet):
    items = []
    for wav in sorted(Path(corpus).glob("*.wav")):
        x, sr = sf.read(str(wav), dtype="float32")
        if sr != 16000:
            raise RuntimeError(f"{wav}: {sr} Hz")
        cuts, _ = make_data.convert_cuts(xsheet, wav.with_suffix(".phn"))
        f = features.log_mel(x)
        items.append((wav.stem, f, featurize.frame_labels(cuts, len(f)), wav))
    return items


def whisper_inputs(doc, items):
    """A Whisper-probe model's input for each utterance: its encoder frames (crates/whisper's
    streaming encoder, the `whisper_features` example), repeated onto the 10 ms frames (frame t,
    centred at 0.01 t + 0.0125 s, takes the encoder frame centred nearest, 0.02 k s)."""
    import subprocess
    import tempfile

    import whisper_data

    fe = doc["front_end"]
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([whisper_data.features_bin(), str(fe["window"]), str(fe["hop"]), str(fe["lookahead"]),
                        str(fe["layers"]), tmp] + [str(w) for *_, w in items], check=True, stdout=subprocess.DEVNULL)
        for stem, f, lab, _ in items:
            enc = np.fromfile(Path(tmp) / f"{stem}.f32", dtype="<f4").reshape(-1, fe["dim"])
            k = np.clip(np.round((0.01 * np.arange(len(f)) + 0.0125) / 0.02).astype(int), 0, len(enc) - 1)
            out.append((enc, k))
    return out


def score(json_path, items):
    doc, layers, params = export.read_model(json_path)
    params = [{k: jnp.asarray(v) for k, v in p.items()} for p in params]
    fwd = jax.jit(lambda p, x: model.forward(layers, p, x))
    whisper = whisper_inputs(doc, items) if doc["front_end"].get("kind") == "whisper-encoder" else None
    key = np.array(phonetab.frame_key_of_class())
    mean, std = np.array(doc["mean"], np.float32), np.array(doc["std"], np.float32)
    ph = kc = ks = n = 0
    onehot = np.eye(9)[key][:, 1:]  # [41][8]: class -> keyframe 1..8
    per_class = np.zeros((41, 2))
    for i, (_, f, lab, _) in enumerate(items):
        if whisper:
            enc, k = whisper[i]
            lg = np.asarray(model.forward(layers, params, jnp.asarray(((enc - mean) / std)[None])))[0][k]
        else:
            x = (f - mean) / std
            pad = (-len(x)) % 256
            x = np.concatenate([x, np.zeros((pad, x.shape[1]), np.float32)])
            lg = np.asarray(fwd(params, jnp.asarray(x[None])))[0][: len(f)]
        pred = lg.argmax(-1)
        lab = lab.astype(np.int64)
        ph += int((pred == lab).sum())
        kc += int((key[pred] == key[lab]).sum())
        post = np.exp(lg - lg.max(-1, keepdims=True))
        ks += int(((post @ onehot).argmax(-1) + 1 == key[lab]).sum())
        n += len(lab)
        np.add.at(per_class, (lab, 0), 1)
        np.add.at(per_class, (lab, 1), (pred == lab).astype(float))
    return {"model": doc["name"], "n_params": doc.get("n_params"), "right_context": doc["right_context"],
            "frames": n, "phone_accuracy": round(ph / n, 4), "keyframe_class_accuracy": round(kc / n, 4),
            "keyframe_class_accuracy_summed_posteriors": round(ks / n, 4),
            "per_phone_recall": {phonetab.classes()[i]: round(per_class[i, 1] / per_class[i, 0], 3)
                                 for i in range(41) if per_class[i, 0] > 0}}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("models", nargs="+")
    ap.add_argument("--corpus", default=str(make_data.ROOT.parent / "shared/corpora/timit-dev"))
    ap.add_argument("--xsheet")
    ap.add_argument("--json")
    a = ap.parse_args()
    if not Path(a.corpus).is_dir():
        print(f"evaluate: {a.corpus} is not there; nothing measured", file=sys.stderr)
        return
    items = load_corpus(a.corpus, make_data.xsheet_bin(a.xsheet))
    res = []
    for m in a.models:
        r = score(m, items)
        print(f"{r['model']}: {len(items)} utterances, {r['frames']} frames: phone {r['phone_accuracy']:.3f}, "
              f"keyframe class {r['keyframe_class_accuracy']:.3f} (by summed posteriors "
              f"{r['keyframe_class_accuracy_summed_posteriors']:.3f}) ({r['n_params']} params, R={r['right_context']})")
        res.append(r)
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=1) + "\n")


if __name__ == "__main__":
    main()
