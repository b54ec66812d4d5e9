"""Writes NAME.card.md, the model card, from the model file, the data manifest and the timit-dev
scores.  Usage: card.py MODEL.json MANIFEST.jsonl EVAL.json"""

import collections
import json
import sys
from pathlib import Path

model_path, manifest_path, eval_path = map(Path, sys.argv[1:4])
doc = json.loads(model_path.read_text())
tr = doc["trained"]
metas = [json.loads(l) for l in manifest_path.read_text().splitlines() if l.strip()]
ev = {r["model"]: r for r in json.loads(eval_path.read_text())}.get(doc["name"])
others = [r for r in json.loads(eval_path.read_text()) if r["model"] != doc["name"]]

by = collections.defaultdict(lambda: [0, 0.0, set(), set()])
natural_s = 0.0
for m in metas:
    k = m["source"] + (f" {m['voice']}" if m["source"] == "festival" else "")
    by[k][0] += 1
    by[k][1] += m["duration"]
    if m["source"] == "espeak":
        by[k][2].add(m["voice"].split("+")[0])
    elif m["source"] not in ("festival",):
        by[k][2].add(m.get("repo", ""))
        natural_s += m["duration"]
    by[k][3].add(m["licence"].split("; text:")[0])

layers = []
for l in doc["layers"]:
    f = {k: v for k, v in l.items() if k not in ("type", "params")}
    layers.append(f"{l['type']}" + (f" {f}" if f else ""))

fe = doc["front_end"]
whisper = fe.get("kind") == "whisper-encoder"
if whisper:
    look_min = fe["lookahead"] * 10 + 12.4
    look_max = (fe["hop"] + fe["lookahead"]) * 10 + 12.4
    summary = (f"every 20 ms out, each from Whisper {fe['model']}'s encoder on the last {fe['window'] * 10} ms "
               f"(re-encoded every {fe['hop'] * 10} ms), having heard {look_min:.1f} to {look_max:.1f} ms past "
               f"the frame's centre")
    input_line = (f"- Input: Whisper {fe['model']}'s encoder frames ({fe['dim']} values per 20 ms): its causal "
                  f"log-mel (80 Slaney bands, log10, Whisper's scaling), its convolutions and its first "
                  f"{fe['layers']} blocks, on a sliding window of {fe['window']} mel frames every {fe['hop']}, "
                  f"frames settled {fe['lookahead']} mel frames before the window's end "
                  "(crates/acoustic/src/encoder.rs; docs/ACOUSTIC.md); normalised by the mean and std in the "
                  "model file. The encoder's weights are OpenAI's (MIT), from the installed Whisper model "
                  "(tools/setup), not in this file.")
else:
    summary = (f"every 10 ms out, with a fixed lookahead of {doc['right_context']} frames "
               f"({doc['right_context'] * 10 + 12.5} ms past the frame's centre)")
    input_line = ("- Input: 40 log-mel energies (25 ms Hann window, 10 ms hop, 512-point FFT, HTK mel 20-7600 Hz, "
                  "natural log floored at 1e-10), normalised by the mean and std in the model file.")
lines = [
    f"# Model card: {doc['name']}",
    "",
    f"A streaming frame classifier: 16 kHz audio in, a posterior over xsheet's 41 phones (the "
    f"`xsheet_core::Phone` set, `pau` = silence) {summary}. "
    f"Format `xsheet-acoustic-1` (docs/ACOUSTIC.md, crates/acoustic), trained by tools/train.",
    "",
    "## Network",
    "",
    f"- Design `{tr['design']}`, {doc['n_params']:,} parameters ({doc['n_params'] * 4 / 1e6:.1f} MB of f32), "
    f"right context R = {doc['right_context']}.",
    "- Layers: " + "; ".join(layers) + ".",
    input_line,
    "",
    "## Training data",
    "",
    "| source | clips | minutes | voices / origin | licence |",
    "|---|---|---|---|---|",
]
for k, (n, dur, voices, lic) in sorted(by.items()):
    v = ", ".join(sorted(x for x in voices if x)) or "-"
    lines.append(f"| {k} | {n} | {dur / 60:.1f} | {v} | {'; '.join(sorted(lic))} |")
lines += [
    "",
    "Labels: Festival's own segment times (`utt.save.segs`) and eSpeak NG's phoneme events (exact: "
    "the synthesiser's own), and for natural speech the offline aligner (`xsheet cuts --transcript`, "
    "PocketSphinx; not exact). Text of the synthetic clips: Harvard sentences 1-300 (IEEE 1969, public domain). "
    "eSpeak clips with phone labels xsheet's eSpeak table does not know (`;`, `aI2`, `t[`) were left out.",
    "",
    "Not used: Piper `en_US-joe-medium` (its base voice, lessac, is research-only data: see docs/VOICES.md); "
    "Kokoro; Flite; timit-dev (measurement only).",
    "",
    "Augmentation (tools/train/augment.py), per clip one clean copy plus augmented ones (natural clips get more): "
    "sox speed 0.88-1.12 (moves formants), tempo 0.8-1.25, pitch +-250 cents; synthetic exponentially decaying "
    "room impulse responses (RT60 0.15-0.9 s); microphone colour (random tilt and peaks, +-8 dB); "
    "band-limiting (high-pass 80-400 Hz, low-pass 3-7 kHz); white-to-brown coloured noise at 0-50 dB SNR; "
    "level -35 to -1 dBFS peak.",
    "",
    "## Training",
    "",
    f"- {tr['steps']} steps (of {tr['steps_planned']} planned{', stopped early by the time cap' if tr['stopped_early'] else ''}), "
    f"batch {tr['batch']} x {tr['chunk_frames']} frames, AdamW lr {tr['lr']} (warm-up, cosine), "
    f"{tr['train_frames']:,} training frames ({tr['train_frames'] / 360000:.2f} h incl. augmented copies).",
    f"- Wall time {tr['wall_minutes']} min on one CPU core of a shared 2-core machine ({tr['framework']}; {tr['threads']}).",
    f"- Held-out clips of the training distribution: frame accuracy {tr['held_out_frame_accuracy']:.3f}.",
    "",
    "## Accuracy on timit-dev (measurement only; never trained or tuned on)",
    "",
]
if ev:
    lines += [
        f"80 utterances, 8 speakers, {ev['frames']:,} frames of 10 ms (all frames, silences included), "
        f"TIMIT labels read into the internal set by xsheet's TIMIT table (tools/train/evaluate.py):",
        "",
        "| model | phone frame accuracy | keyframe-class frame accuracy |",
        "|---|---|---|",
        f"| **{doc['name']}** | {ev['phone_accuracy']:.3f} | {ev['keyframe_class_accuracy']:.3f} |",
    ]
    for r in others:
        lines.append(f"| {r['model']} | {r['phone_accuracy']:.3f} | {r['keyframe_class_accuracy']:.3f} |")
    lines += ["", "Keyframe class: crates/core/src/keymap.rs's default table (a diphthong's first key, an "
              "allophone's `elsewhere` key), for the arg-max phone against the hand-labelled phone."]
else:
    lines.append("Not measured (timit-dev was not there).")
lines += [
    "",
    "## Intended use and limits",
    "",
    "- For xsheet's live lip-sync (`StreamingSource`) and as a fast offline recogniser: frame posteriors that a "
    "decoder turns into phone cuts. Mouth shapes, not transcription.",
    ("- The head was trained mostly on synthetic speech (three Festival voices and eSpeak NG), with only "
     f"{natural_s / 60:.0f} minutes of natural speech, over an encoder pretrained by OpenAI on 680,000 hours "
     "of natural speech: it carries across to real voices far better than a network trained here from "
     "scratch, but its phone classes have still been taught by few speakers."
     if whisper else
     "- Trained mostly on synthetic speech (three Festival voices and eSpeak NG), with only "
     f"{natural_s / 60:.0f} minutes of "
     "natural speech; it has heard few real speakers, accents, children, or spontaneous speech. Expect "
     "lower accuracy on real voices than on synthetic ones, and on noisy or far-field audio."),
    "- US/UK English read speech only.",
    "- Frame-level arg-max is noisy; use it through a smoothing decoder.",
    "",
    f"Weights: `{doc['weights_file']}`, SHA-256 `{doc['weights_sha256']}`.",
]
out = model_path.with_name(doc["name"] + ".card.md")
out.write_text("\n".join(lines) + "\n")
print(f"card: wrote {out}")
