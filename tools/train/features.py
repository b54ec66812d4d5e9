"""The log-mel front end of the streaming acoustic model, exactly as docs/ACOUSTIC.md
(the contract with crates/acoustic) states it, in numpy. Checked against librosa by vectors.py.

Frame t covers samples [160 t, 160 t + 400); periodic Hann window; 512-point FFT; power spectrum;
40 triangular HTK-mel filters from 20 to 7600 Hz (peak 1, no area normalisation); natural log of
max(energy, 1e-10). No padding, centring, pre-emphasis, dither or DC removal."""

import numpy as np

SAMPLE_RATE = 16000
WINDOW = 400
HOP = 160
N_FFT = 512
N_MELS = 40
F_MIN = 20.0
F_MAX = 7600.0
LOG_FLOOR = 1e-10

FRONT_END = {
    "sample_rate": SAMPLE_RATE,
    "window": WINDOW,
    "hop": HOP,
    "n_fft": N_FFT,
    "n_mels": N_MELS,
    "f_min": F_MIN,
    "f_max": F_MAX,
    "log_floor": LOG_FLOOR,
}


def hz_to_mel(f):
    return 2595.0 * np.log10(1.0 + np.asarray(f, dtype=np.float64) / 700.0)


def mel_to_hz(m):
    return 700.0 * (10.0 ** (np.asarray(m, dtype=np.float64) / 2595.0) - 1.0)


def mel_filters():
    """[40][257] triangular filters in Hz between mel-spaced edges."""
    edges = mel_to_hz(np.linspace(hz_to_mel(F_MIN), hz_to_mel(F_MAX), N_MELS + 2))
    freqs = np.arange(N_FFT // 2 + 1) * SAMPLE_RATE / N_FFT
    fb = np.zeros((N_MELS, N_FFT // 2 + 1))
    for m in range(N_MELS):
        lo, mid, hi = edges[m], edges[m + 1], edges[m + 2]
        up = (freqs - lo) / (mid - lo)
        down = (hi - freqs) / (hi - mid)
        fb[m] = np.maximum(0.0, np.minimum(up, down))
    return fb


_WINDOW = 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(WINDOW) / WINDOW)
_FB = mel_filters()


def n_frames(n_samples):
    return 0 if n_samples < WINDOW else (n_samples - WINDOW) // HOP + 1


def log_mel(samples):
    """[T][40] float32 log-mel energies (before normalisation) of 16 kHz samples in [-1, 1]."""
    x = np.asarray(samples, dtype=np.float64)
    t = n_frames(len(x))
    if t == 0:
        return np.zeros((0, N_MELS), dtype=np.float32)
    idx = np.arange(WINDOW)[None, :] + HOP * np.arange(t)[:, None]
    frames = x[idx] * _WINDOW[None, :]
    spec = np.fft.rfft(frames, n=N_FFT, axis=1)
    power = spec.real ** 2 + spec.imag ** 2
    mel = power @ _FB.T
    return np.log(np.maximum(mel, LOG_FLOOR)).astype(np.float32)


def frame_centres(t):
    """Time stamps (s) of frames 0..t-1: their centres."""
    return (HOP * np.arange(t) + WINDOW / 2) / SAMPLE_RATE
