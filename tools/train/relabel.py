"""Label every clip of a data folder as `xsheet sync` labels speech: the transcript, forced-aligned
by xsheet's offline aligner (CMU dictionary pronunciations, PocketSphinx boundaries), into
DATA/cuts-sync/ID.json.

  relabel.py --data DIR [--jobs 2] [--xsheet BIN]

The synthetic clips' own cuts (DATA/cuts/) are the engines' exact timings in the engines' own
phones; a model trained on them learns the speech. A model trained on these cuts learns to show
what `xsheet sync` shows (issue 11's "same as sync"). Clips that the aligner already labelled
(the natural ones) are copied. Where the text does not fit the audio (an engine that misread a
word), xsheet aligns the words Whisper hears instead, as sync would: kept. Where nothing aligns
and xsheet falls back to allphone decoding (its cuts have no words), the clip is left out, and
said so; so is a clip the aligner fails on. whisper_data.py labels those from cuts/ and says so
too. Clips already relabelled are kept (and checked again)."""

import argparse
import json
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import make_data


def decoded_not_aligned(path):
    """True for cuts with no words: xsheet fell back to allphone decoding."""
    return not json.loads(path.read_text()).get("words")


def align(xsheet, wav, text, out):
    r = subprocess.run([xsheet, "cuts", str(wav), "--transcript", text, "--no-check", "--format", "json",
                        "--progress", "none", "-o", str(out)], capture_output=True, text=True)
    if r.returncode != 0:
        out.unlink(missing_ok=True)
        return r.stderr.strip()[:300] or f"exit {r.returncode}"
    if decoded_not_aligned(out):
        out.unlink()
        return "nothing aligned (xsheet decoded phones instead): " + r.stderr.strip()[:200]
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", required=True)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--xsheet")
    a = ap.parse_args()
    xsheet = make_data.xsheet_bin(a.xsheet)
    data = Path(a.data)
    out = data / "cuts-sync"
    out.mkdir(exist_ok=True)
    metas = [json.loads(l) for l in (data / "manifest.jsonl").read_text().splitlines() if l.strip()]
    todo, copied, dropped = [], 0, []
    for m in metas:
        dst = out / f"{m['id']}.json"
        natural = m.get("timing", "").startswith("offline aligner")
        if dst.exists() and dst.stat().st_size > 0:
            if not natural and decoded_not_aligned(dst):
                dst.unlink()
                dropped.append(m["id"])
            continue
        if natural:
            shutil.copyfile(data / "cuts" / f"{m['id']}.json", dst)
            copied += 1
        else:
            todo.append(m)
    if dropped:
        print(f"relabel: {len(dropped)} clips relabelled before had no aligned words (xsheet decoded "
              f"phones instead): left out (first: {', '.join(dropped[:5])})", file=sys.stderr)
    print(f"relabel: {len(metas)} clips; {copied} copied (aligner-labelled already); aligning {len(todo)}",
          file=sys.stderr, flush=True)
    with ThreadPoolExecutor(a.jobs) as pool:
        errs = list(pool.map(lambda m: align(xsheet, data / "wav" / f"{m['id']}.wav", m["text"],
                                             out / f"{m['id']}.json"), todo))
    failed = [(m["id"], e) for m, e in zip(todo, errs) if e]
    for cid, e in failed:
        print(f"relabel: {cid}: left out: {e}", file=sys.stderr)
    print(f"relabel: {len(todo) - len(failed)} aligned, {len(failed)} failed", file=sys.stderr)


if __name__ == "__main__":
    main()
