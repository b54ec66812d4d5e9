"""The live session from Python: an iterator of frames at delay D.

The example (examples/live_wav.py, a WAV at real-time pace) against `xsheet live --input`, as
crates/cli/tests/live_wav.rs checks the Rust example. A frame goes out once the audio up to its
deadline has been heard, so it depends on the audio only (a paced file gives the recogniser the
same 10 ms chunks every run): every frame, picture and provenance, is the same, at D = 150 ms and
at D = 400 ms (where most are final). Only a frame the wall clock sent ahead of its audio (the
machine more than one frame behind) may differ; both programs count those, and when either did,
only the frames final in both are compared.
"""

import re

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

import xsheet
from conftest import FIXTURES, cli

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "live_wav.py"


def ahead(stderr):
    found = re.search(r"(\d+) frames sent ahead of their audio", stderr)
    assert found, stderr
    return int(found.group(1))


def from_cli(wav, delay_ms):
    done = cli("live", "--input", wav, "--delay-ms", delay_ms)
    out = done.stdout.decode()
    rows = []
    for line in out.splitlines():
        f = json.loads(line)
        assert isinstance(f["latency_ms"], (int, float))
        rows.append((f["frame"], f["time"], (f["from"], f["to"], f["offset"], f["phone"], f["eyes"], f["emotion"]), f["provenance"]))
    return rows, ahead(done.stderr.decode())


def from_example(wav, delay_ms):
    done = subprocess.run([sys.executable, str(EXAMPLE), str(wav), str(delay_ms)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0] == "frame\ttime\tfrom\tto\toffset\tphone\teyes\temotion\tprovenance\tlatency_ms"
    rows = []
    for line in lines[1:]:
        c = line.split("\t")
        assert len(c) == 10, line
        float(c[9])  # every frame has its latency
        emotion = None if c[7] == "-" else c[7]
        rows.append((int(c[0]), float(c[1]), (int(c[2]), int(c[3]), int(c[4]), c[5], c[6], emotion), c[8]))
    assert "latency p50" in done.stderr
    return rows, ahead(done.stderr)


@pytest.mark.parametrize("delay_ms", [150, 400])
def test_the_python_example_prints_the_frames_of_xsheet_live(delay_ms):
    wav = FIXTURES / "movie.wav"
    (ours, ours_ahead), (theirs, theirs_ahead) = from_example(wav, delay_ms), from_cli(wav, delay_ms)
    assert [(n, round(t, 6)) for n, t, _, _ in ours] == [(n, round(t, 6)) for n, t, _, _ in theirs]
    both_final = [(a, b) for a, b in zip(ours, theirs) if a[3] == "final" and b[3] == "final"]
    same = sum(a[2:] == b[2:] for a, b in zip(ours, theirs))
    print(f"\nD = {delay_ms} ms: {same}/{len(ours)} frames the same, {len(both_final)} final in both; "
          f"sent ahead of their audio: example {ours_ahead}, xsheet live {theirs_ahead}")
    compared = zip(ours, theirs) if ours_ahead == 0 and theirs_ahead == 0 else both_final
    for a, b in compared:
        assert a[2:] == b[2:], f"frame {a[0]} differs: {a} vs {b}"
    if delay_ms == 400:
        assert len(both_final) > len(ours) // 2


def test_a_paced_file_runs_at_real_time_and_reports_latency():
    length = xsheet.duration(str(FIXTURES / "love.wav"))
    started = time.perf_counter()
    with xsheet.live(str(FIXTURES / "love.wav"), delay_ms=150) as session:
        assert session.output_delay == pytest.approx(0.15)
        frames = list(session)
        stats = session.stop()
    took = time.perf_counter() - started
    assert took >= length * 0.9, f"{length:.2f} s of audio went out in {took:.2f} s"
    assert [f.index for f in frames] == list(range(len(frames))) and stats["frames"] == len(frames)
    latencies = [f.latency_ms for f in frames if f.latency_ms is not None]
    assert latencies and stats["latency_max_ms"] >= max(latencies) - 0.1
    # The latency a frame reports is about D: the frame's sound was captured D before it went out.
    assert 100 < stats["latency_p50_ms"] < 400


def test_pushed_samples_give_the_frames_of_the_same_file_pushed_twice():
    import wave
    import array

    with wave.open(str(FIXTURES / "love.wav")) as w:
        assert (w.getnchannels(), w.getsampwidth(), w.getframerate()) == (1, 2, 16000)
        pcm = array.array("h", w.readframes(w.getnframes()))
    samples = [s / 32768.0 for s in pcm]

    def run():
        session = xsheet.live(pushed=True, delay_ms=150)
        session.push(samples, 16000)
        session.finish_input()
        frames = [(f.index, f.frame.from_key, f.frame.to_key, f.frame.offset, f.provenance) for f in session]
        session.stop()
        return frames

    first = run()
    # Pushed at once, the session's clock is the audio pushed: the same frames every time.
    assert first == run()
    assert len(first) == round(xsheet.duration(str(FIXTURES / "love.wav")) * 30)


def test_live_errors_raise():
    with pytest.raises(xsheet.IoError):
        xsheet.live("fixtures/nowhere.wav")
    with pytest.raises(xsheet.ConfigError):
        xsheet.live(str(FIXTURES / "love.wav"), pushed=True)
    session = xsheet.live(pushed=True)
    with pytest.raises(xsheet.ConfigError):
        session.push([0.0] * 160, 44100)
    session.stop()
    with pytest.raises(xsheet.ConfigError):
        session.stop()
