"""Makes the training clips: 16 kHz mono WAVs with phone cuts in the internal set (41 phones),
and a manifest (manifest.jsonl: one clip a line, with its source, licence, text and voice).

  make_data.py --out DIR [--tiny] [--sentences N] [--xsheet PATH]

Sources:
- Festival (Debian festival, festvox-us-slt-hts, festvox-kallpc16k, festvox-kdlpc16k): voices
  cmu_us_slt_arctic_hts, kal_diphone, ked_diphone; the phone timings are Festival's own
  (utt.save.segs), read into the internal set by `xsheet cuts --convert`.
- eSpeak NG (libespeak-ng, in-process through ctypes, with espeakINITIALIZE_PHONEME_EVENTS): its
  phoneme events give each phone's first sample; the labels (eSpeak mnemonics) go through
  `xsheet cuts --convert --alphabet espeak`. Voices: the English voices with variants, random rate
  and pitch.
- Natural speech (natural.tsv): LJSpeech clips from coqui-ai/TTS, Montreal-Forced-Aligner test
  clips, Debian pocketsphinx-testdata; labelled by the offline aligner
  (`xsheet cuts AUDIO --transcript TEXT --format json`). GitHub repositories are read from bare
  git mirrors (GIT_MIRRORS, default /work/.mirror); a source that is not there is skipped, said.
Text: the Harvard sentences (IEEE 1969, public domain), text/harvard.txt.
Piper (joe) is NOT used: its base voice (lessac) data is licensed for research only (docs/VOICES.md).
"""

import argparse
import ctypes
import json
import os
import random
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import soundfile as sf
from scipy.signal import resample_poly

ROOT = Path(__file__).resolve().parents[1].parent
HERE = Path(__file__).resolve().parent

MIRRORS = Path(os.environ.get("GIT_MIRRORS", "/work/.mirror"))
REPOS = {
    "mfa": ("MontrealCorpusTools/Montreal-Forced-Aligner", "f01293108ac1c1025baf5f82ad4820dfb2e21598"),
    "ljspeech": ("coqui-ai/TTS", "dbf1a08a0d4e47fdad6172e433eeb34bc6b13b4e"),
}

FESTIVAL_VOICES = ["cmu_us_slt_arctic_hts", "kal_diphone", "ked_diphone"]
FESTIVAL_LICENCE = {
    "cmu_us_slt_arctic_hts": "Festival (X11-style) + CMU ARCTIC slt HTS voice (Debian festvox-us-slt-hts, EST-2003 licence: any purpose, notice kept)",
    "kal_diphone": "Festival (X11-style) + CMU kal diphone voice (Debian festvox-kallpc16k, CMU licence: any purpose, notice kept)",
    "ked_diphone": "Festival (X11-style) + CMU ked diphone voice (Debian festvox-kdlpc16k, CMU licence: any purpose, notice kept)",
}
# eSpeak voice names as espeak_SetVoiceByName takes them ("en" is English (Great Britain), gmw/en).
ESPEAK_VOICES = ["en-us", "en", "en-029", "en-gb-scotland", "en-gb-x-rp", "en-us-nyc",
                 "en-gb-x-gbclan", "en-gb-x-gbcwmd"]
# Variants: those `espeak-ng --voices=variant` lists, less the robotic, whispered and effect ones.
ESPEAK_SKIP_VARIANTS = re.compile(r"robo|Robot|Demonic|whisper|croak|Tweaky|Storm|AnxiousAndy|fast", re.I)
ESPEAK_LICENCE = "eSpeak NG (GPL-3, run as a library for synthesis only; its output audio is not covered by the GPL)"
HARVARD_LICENCE = "Harvard sentences, IEEE Recommended Practice for Speech Quality Measurements (1969): public domain"


def xsheet_bin(arg):
    for p in ([arg] if arg else []) + [os.environ.get("XSHEET", ""),
                                       str(ROOT / "target/release/xsheet"), str(ROOT / "target/debug/xsheet")]:
        if p and Path(p).is_file():
            return p
    sys.exit("make_data: no xsheet binary (cargo build -p xsheet-cli, or give --xsheet / XSHEET)")


def convert_cuts(xsheet, path, alphabet=None):
    cmd = [xsheet, "cuts", "--convert", str(path), "--format", "json"]
    if alphabet:
        cmd += ["--alphabet", alphabet]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{path}: xsheet cuts --convert failed: {r.stderr.strip()}")
    return json.loads(r.stdout)["phones"], r.stderr.strip()


def write_clip(out, cid, audio, phones, meta, manifest):
    sf.write(str(out / "wav" / f"{cid}.wav"), np.clip(audio, -1, 1).astype(np.float32), 16000, subtype="PCM_16")
    (out / "cuts" / f"{cid}.json").write_text(json.dumps({"phones": phones}))
    meta = dict(meta, id=cid, duration=round(len(audio) / 16000, 3))
    manifest.write(json.dumps(meta) + "\n")


# --- Festival ------------------------------------------------------------------------------
def festival(out, sentences, xsheet, manifest):
    tmp = Path(tempfile.mkdtemp(prefix="festival-"))
    n = 0
    for voice in FESTIVAL_VOICES:
        scm = tmp / f"{voice}.scm"
        with open(scm, "w") as f:
            f.write(f"(voice_{voice})\n")
            for i, s in sentences:
                s2 = s.replace("\\", " ").replace('"', " ")
                base = tmp / f"{voice}-{i:03d}"
                f.write(f'(let ((utt (SynthText "{s2}"))) (utt.save.segs utt "{base}.segs") '
                        f'(utt.wave.resample utt 16000) (utt.save.wave utt "{base}.wav" \'riff))\n')
        r = subprocess.run(["festival", "--batch", str(scm)], capture_output=True, text=True)
        if r.returncode != 0:
            print(f"make_data: festival {voice} failed: {r.stderr.strip()[:300]}", file=sys.stderr)
            continue
        for i, s in sentences:
            base = tmp / f"{voice}-{i:03d}"
            if not base.with_suffix(".wav").exists():
                print(f"make_data: festival {voice} made no wave for sentence {i}", file=sys.stderr)
                continue
            audio, sr = sf.read(str(base.with_suffix(".wav")), dtype="float32")
            if sr != 16000:
                raise RuntimeError(f"{base}.wav: {sr} Hz")
            phones, _ = convert_cuts(xsheet, base.with_suffix(".segs"))
            write_clip(out, f"fest-{voice}-{i:03d}", audio, phones,
                       {"source": "festival", "voice": voice, "text": s, "sentence": i,
                        "timing": "exact (utt.save.segs)",
                        "licence": FESTIVAL_LICENCE[voice] + "; text: " + HARVARD_LICENCE}, manifest)
            n += 1
    print(f"make_data: festival: {n} clips", file=sys.stderr)


# --- eSpeak NG -----------------------------------------------------------------------------
class _Id(ctypes.Union):
    _fields_ = [("number", ctypes.c_int), ("name", ctypes.c_char_p), ("string", ctypes.c_char * 8)]


class _Event(ctypes.Structure):
    _fields_ = [("type", ctypes.c_int), ("unique_identifier", ctypes.c_uint), ("text_position", ctypes.c_int),
                ("length", ctypes.c_int), ("audio_position", ctypes.c_int), ("sample", ctypes.c_int),
                ("user_data", ctypes.c_void_p), ("id", _Id)]


_EVENT_PHONEME, _AUDIO_OUTPUT_SYNCHRONOUS, _INIT_PHONEME_EVENTS = 7, 2, 1
_RATE, _PITCH, _RANGE = 1, 3, 4


class Espeak:
    def __init__(self):
        self.lib = ctypes.CDLL("libespeak-ng.so.1")
        self.sr = self.lib.espeak_Initialize(_AUDIO_OUTPUT_SYNCHRONOUS, 0, None, _INIT_PHONEME_EVENTS)
        if self.sr <= 0:
            raise RuntimeError("espeak_Initialize failed")
        cb_type = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.POINTER(ctypes.c_short), ctypes.c_int, ctypes.POINTER(_Event))
        self._cb = cb_type(self._callback)
        self.lib.espeak_SetSynthCallback(self._cb)

    def _callback(self, wav, n, events):
        if n > 0:
            self._wav.append(np.ctypeslib.as_array(wav, (n,)).copy())
        i = 0
        while events[i].type != 0:
            if events[i].type == _EVENT_PHONEME:
                self._events.append((events[i].sample, events[i].id.string.decode("ascii", "replace")))
            i += 1
        return 0

    def variants(self):
        """The usable variants ('' = none): listed by espeak-ng, settable on en-us, not skipped."""
        r = subprocess.run(["espeak-ng", "--voices=variant"], capture_output=True, text=True, check=True)
        names = [l.split()[4].split("/", 1)[1] for l in r.stdout.splitlines()[1:] if len(l.split()) >= 5]
        ok = [""] + [f"+{n}" for n in names if not ESPEAK_SKIP_VARIANTS.search(n)
                     and self.lib.espeak_SetVoiceByName(f"en-us+{n}".encode()) == 0]
        print(f"make_data: espeak: {len(ok) - 1} variants usable of {len(names)} listed", file=sys.stderr)
        return ok

    def say(self, text, voice, rate, pitch, rng):
        if self.lib.espeak_SetVoiceByName(voice.encode()) != 0:
            raise RuntimeError(f"eSpeak voice {voice!r} not found")
        self.lib.espeak_SetParameter(_RATE, rate, 0)
        self.lib.espeak_SetParameter(_PITCH, pitch, 0)
        self.lib.espeak_SetParameter(_RANGE, rng, 0)
        self._wav, self._events = [], []
        t = text.encode()
        self.lib.espeak_Synth(t, len(t) + 1, 0, 1, 0, 0, None, None)
        self.lib.espeak_Synchronize()
        audio = (np.concatenate(self._wav).astype(np.float32) / 32768.0) if self._wav else np.zeros(0, np.float32)
        return audio, list(self._events)


def espeak(out, sentences, xsheet, manifest, per_sentence, seed):
    es = Espeak()
    variants = es.variants()
    rnd = random.Random(seed)
    tmp = Path(tempfile.mkdtemp(prefix="espeak-"))
    n = 0
    for i, s in sentences:
        for k in range(per_sentence):
            voice = rnd.choice(ESPEAK_VOICES) + rnd.choice(variants)
            rate, pitch, prange = rnd.randint(130, 230), rnd.randint(15, 85), rnd.randint(20, 90)
            audio, events = es.say(s, voice, rate, pitch, prange)
            if len(audio) == 0 or not events:
                print(f"make_data: espeak {voice} said nothing for sentence {i}", file=sys.stderr)
                continue
            dur = len(audio) / es.sr
            rows = []
            first = events[0][0]
            if first > 0:
                rows.append((0.0, first / es.sr, "_"))
            for j, (sample, ph) in enumerate(events):
                end = events[j + 1][0] if j + 1 < len(events) else len(audio)
                if end <= sample:
                    continue
                ph = "_" if ph.startswith("_") else ph
                rows.append((sample / es.sr, end / es.sr, ph))
            tsv = tmp / f"{i}-{k}.tsv"
            tsv.write_text("".join(f"{a:.6f}\t{b:.6f}\t{p}\n" for a, b, p in rows))
            try:
                phones, warn = convert_cuts(xsheet, tsv, "espeak")
            except RuntimeError as e:
                print(f"make_data: espeak sentence {i} ({voice}) skipped: {e}", file=sys.stderr)
                continue
            audio16 = resample_poly(audio, 320, 441).astype(np.float32) if es.sr == 22050 else audio
            if es.sr not in (22050, 16000):
                raise RuntimeError(f"eSpeak rate {es.sr}")
            write_clip(out, f"espeak-{i:03d}-{k}", audio16, phones,
                       {"source": "espeak", "voice": voice, "rate_wpm": rate, "pitch": pitch, "range": prange,
                        "text": s, "sentence": i, "timing": "exact (eSpeak NG phoneme events)",
                        "licence": ESPEAK_LICENCE + "; text: " + HARVARD_LICENCE}, manifest)
            n += 1
    print(f"make_data: espeak: {n} clips ({dur:.1f} s last)", file=sys.stderr)


# --- natural speech ------------------------------------------------------------------------
def git_show(source, path):
    repo, commit = REPOS[source]
    gitdir = MIRRORS / repo.replace("/", "+") / "repo"
    if not gitdir.is_dir():
        return None
    r = subprocess.run(["git", "--git-dir", str(gitdir), "show", f"{commit}:{path}"], capture_output=True)
    if r.returncode != 0:
        raise RuntimeError(f"{repo}@{commit}:{path}: {r.stderr.decode().strip()}")
    return r.stdout


def decode16k(data_or_path, suffix, raw=False):
    """Any audio (bytes or a path) -> 16 kHz mono float32, through ffmpeg."""
    with tempfile.NamedTemporaryFile(suffix=suffix) as f:
        if isinstance(data_or_path, bytes):
            f.write(data_or_path)
            f.flush()
            src = f.name
        else:
            src = str(data_or_path)
        pre = ["-f", "s16le", "-ar", "16000", "-ac", "1"] if raw else []
        r = subprocess.run(["ffmpeg", "-v", "error", *pre, "-i", src, "-ac", "1", "-ar", "16000", "-f", "f32le", "-"],
                           capture_output=True)
        if r.returncode != 0:
            raise RuntimeError(f"ffmpeg could not decode {src}: {r.stderr.decode().strip()}")
        return np.frombuffer(r.stdout, dtype="<f4").copy()


def clean_text(t):
    t = re.sub(r"<[^>]*>|\[[^\]]*\]|\([^)]*\)", " ", t)
    return " ".join(t.split())


def natural_items():
    """(source, location, audio bytes or path, suffix, raw, transcript, licence) for each clip."""
    for line in (HERE / "natural.tsv").read_text().splitlines():
        if not line.strip() or line.startswith("#"):
            continue
        source, loc, text, licence = line.split("\t")
        if source == "mfa":
            audio = git_show("mfa", loc)
            if audio is None:
                print(f"make_data: no mirror of {REPOS['mfa'][0]}; MFA clips skipped", file=sys.stderr)
                continue
            if text.endswith(".lab"):
                text = git_show("mfa", text).decode("utf-8").strip()
            yield source, loc, audio, Path(loc).suffix, False, clean_text(text).lower(), licence
        elif source == "ljspeech":
            meta = git_show("ljspeech", loc)
            if meta is None:
                print(f"make_data: no mirror of {REPOS['ljspeech'][0]}; LJSpeech clips skipped", file=sys.stderr)
                continue
            for row in meta.decode("utf-8").splitlines():
                parts = row.split("|")
                if len(parts) < 3:
                    continue
                wav = f"tests/data/ljspeech/wavs/{parts[0]}.wav"
                yield source, wav, git_show("ljspeech", wav), ".wav", False, clean_text(parts[2]), licence
        elif source == "pocketsphinx":
            p = Path(loc)
            if not p.exists():
                print(f"make_data: {loc} is not there (Debian pocketsphinx-testdata); skipped", file=sys.stderr)
                continue
            if p.suffix == ".raw":
                yield source, loc, p, ".raw", True, text, licence
                continue
            for row in p.read_text().splitlines():
                m = re.match(r"\s*(.*?)\s*\((\S+)\)\s*$", row)
                if not m:
                    continue
                wav = p.parent / f"{m.group(2)}.wav"
                if wav.exists():
                    yield source, str(wav), wav, ".wav", False, clean_text(m.group(1)), licence


def natural(out, xsheet, manifest, limit=None):
    tmp = Path(tempfile.mkdtemp(prefix="natural-"))
    n = 0
    for source, loc, audio, suffix, raw, text, licence in natural_items():
        if limit is not None and n >= limit:
            break
        try:
            x = decode16k(audio, suffix, raw)
        except RuntimeError as e:
            print(f"make_data: {loc}: {e}", file=sys.stderr)
            continue
        wav = tmp / "clip.wav"
        sf.write(str(wav), x, 16000, subtype="PCM_16")
        r = subprocess.run([xsheet, "cuts", str(wav), "--transcript", text, "--format", "json", "--progress", "none"],
                           capture_output=True, text=True)
        if r.returncode != 0:
            print(f"make_data: {loc}: aligner failed: {r.stderr.strip()[:300]}", file=sys.stderr)
            continue
        phones = json.loads(r.stdout)["phones"]
        cid = f"nat-{source}-{Path(loc).stem}"
        write_clip(out, cid, x, phones,
                   {"source": source, "location": loc, "repo": REPOS.get(source, ("debian", ""))[0],
                    "commit": REPOS.get(source, ("", ""))[1], "text": text,
                    "timing": "offline aligner (xsheet cuts --transcript)",
                    "aligner_warnings": r.stderr.strip()[:500], "licence": licence}, manifest)
        n += 1
    print(f"make_data: natural: {n} clips", file=sys.stderr)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True)
    ap.add_argument("--tiny", action="store_true", help="a few clips of each kind (CI)")
    ap.add_argument("--sentences", type=int, default=300, help="Harvard sentences used (of text/harvard.txt)")
    ap.add_argument("--espeak-per-sentence", type=int, default=6)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--xsheet")
    ap.add_argument("--no-natural", action="store_true")
    a = ap.parse_args()
    xsheet = xsheet_bin(a.xsheet)
    out = Path(a.out)
    (out / "wav").mkdir(parents=True, exist_ok=True)
    (out / "cuts").mkdir(parents=True, exist_ok=True)
    lines = [s.strip() for s in (HERE / "text/harvard.txt").read_text().splitlines() if s.strip()]
    n = 6 if a.tiny else a.sentences
    sentences = list(enumerate(lines[:n], start=1))
    with open(out / "manifest.jsonl", "w") as manifest:
        festival(out, sentences, xsheet, manifest)
        espeak(out, sentences, xsheet, manifest, 2 if a.tiny else a.espeak_per_sentence, a.seed)
        if not a.no_natural:
            natural(out, xsheet, manifest, limit=3 if a.tiny else None)


if __name__ == "__main__":
    main()
