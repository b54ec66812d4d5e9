"""Augmentation of a 16 kHz clip: speed (formant shift) and tempo and pitch through sox,
reverberation (synthetic exponentially decaying RIRs), microphone colour (random smooth EQ),
band-limiting, coloured noise at a random SNR, and level. Returns the new audio and the factor
by which its times are scaled (new time = old time * time_scale)."""

import subprocess
import tempfile

import numpy as np
import soundfile as sf
from scipy.signal import fftconvolve

SR = 16000


def sox_warp(x, speed, tempo, cents):
    """sox speed S (resampled: pitch and formants move), tempo -s T (speech WSOLA), pitch C."""
    with tempfile.NamedTemporaryFile(suffix=".wav") as fi, tempfile.NamedTemporaryFile(suffix=".wav") as fo:
        sf.write(fi.name, x, SR, subtype="FLOAT")
        effects = []
        if speed != 1.0:
            effects += ["speed", f"{speed:.4f}"]
        if tempo != 1.0:
            effects += ["tempo", "-s", f"{tempo:.4f}"]
        if cents != 0:
            effects += ["pitch", f"{cents:.0f}"]
        r = subprocess.run(["sox", "-q", fi.name, fo.name, *effects, "rate", "-h", str(SR)], capture_output=True)
        if r.returncode != 0:
            raise RuntimeError(f"sox {' '.join(effects)} failed: {r.stderr.decode().strip()}")
        y, sr = sf.read(fo.name, dtype="float32")
    if y.ndim > 1:
        y = y[:, 0]
    return y, 1.0 / (speed * tempo)


def rir(rng):
    rt60 = rng.uniform(0.15, 0.9)
    n = int(rt60 * SR)
    t = np.arange(n) / SR
    h = rng.standard_normal(n) * np.exp(-6.908 * t / rt60)
    h[: int(0.002 * SR)] = 0.0  # first reflections arrive a little after the direct sound
    drr = 10 ** (rng.uniform(-3, 12) / 10)  # direct-to-reverberant energy ratio
    h *= np.sqrt(1.0 / (drr * np.sum(h ** 2) + 1e-12))
    h[0] = 1.0
    return h


def colour_gain(n, rng, band_limit):
    """Gain per rfft bin: spectral tilt, a few peaks/dips (microphone colour), maybe a band limit."""
    f = np.fft.rfftfreq(n, 1.0 / SR)
    lf = np.log2(np.maximum(f, 20.0) / 1000.0)
    db = rng.uniform(-3, 3) * lf
    for _ in range(rng.integers(1, 5)):
        c, w, g = rng.uniform(-2.5, 2.5), rng.uniform(0.2, 1.2), rng.uniform(-8, 8)
        db += g * np.exp(-0.5 * ((lf - c) / w) ** 2)
    gain = 10 ** (db / 20)
    if band_limit:
        lo, hi = rng.uniform(80, 400), rng.uniform(3000, 7000)
        gain *= 1.0 / np.sqrt(1 + (lo / np.maximum(f, 1.0)) ** 8)
        gain *= 1.0 / np.sqrt(1 + (f / hi) ** 12)
    return gain


def coloured_noise(n, rng):
    alpha = rng.uniform(0.0, 2.0)  # 0 white, 1 pink, 2 brown
    spec = np.fft.rfft(rng.standard_normal(n))
    f = np.fft.rfftfreq(n, 1.0 / SR)
    spec *= 1.0 / np.maximum(f, 20.0) ** (alpha / 2)
    y = np.fft.irfft(spec, n)
    return y / (np.std(y) + 1e-12)


def add_noise(x, rng, snr_db):
    p = np.mean(x ** 2) + 1e-12
    return x + coloured_noise(len(x), rng) * np.sqrt(p / 10 ** (snr_db / 10))


def level(x, rng):
    peak = np.max(np.abs(x)) + 1e-9
    return x * (10 ** (rng.uniform(-35, -1) / 20) / peak)


def clean(x, rng):
    """The 'clean' copy: level and a faint noise floor (no digital silence)."""
    return np.clip(level(add_noise(x, rng, rng.uniform(35, 55)), rng), -1, 1).astype(np.float32), 1.0


def augment(x, rng):
    x = np.asarray(x, np.float64)
    speed = rng.uniform(0.88, 1.12) if rng.random() < 0.7 else 1.0
    tempo = rng.uniform(0.8, 1.25) if rng.random() < 0.6 else 1.0
    cents = rng.uniform(-250, 250) if rng.random() < 0.4 else 0
    scale = 1.0
    if speed != 1.0 or tempo != 1.0 or cents != 0:
        x, scale = sox_warp(x.astype(np.float32), speed, tempo, cents)
        x = np.asarray(x, np.float64)
    if rng.random() < 0.45:
        x = fftconvolve(x, rir(rng))[: len(x)]
    if rng.random() < 0.8:
        n = len(x)
        x = np.fft.irfft(np.fft.rfft(x) * colour_gain(n, rng, rng.random() < 0.3), n)
    x = add_noise(x, rng, rng.uniform(0, 30) if rng.random() < 0.8 else rng.uniform(30, 50))
    return np.clip(level(x, rng), -1, 1).astype(np.float32), scale
