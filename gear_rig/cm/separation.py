"""Discrete/random separation before bearing diagnostics: take out what is periodic (the gear meshes, the shafts'
orders) so that the bearing's random-like impacts remain for the envelope analysis.

- `cepstral_prewhitening(x)`: CPW, x_w = IFFT(X / |X|): the real cepstrum set to zero at every quefrency but
  zero, so every discrete line and every resonance is flattened to the same level at once, no speed or tooth count
  needed (Sawalhi & Randall 2011, "Signal pre-whitening using cepstrum editing (liftering) to enhance fault
  detection in rolling element bearings", Proc. COMADEM; Borghesani, Pennacchi, Randall, Sawalhi & Ricci 2013,
  "Application of cepstrum pre-whitening for the diagnosis of bearing faults under variable speed conditions",
  MSSP 36, 370-384). A bearing fault's impacts keep their repetition in the phase, so the squared envelope of the
  whitened signal still shows the fault frequency; the gears' lines do not dominate it any more.
- `synchronous_residual(x, period)`: the signal minus its synchronous average over a period of whole samples (the
  time-domain TSA subtraction for a constant speed: Randall & Antoni 2011, sec. 3.2), e.g. a gear train's common
  period.
"""

from __future__ import annotations

import numpy as np


def cepstral_prewhitening(x, eps: float = 1e-12) -> np.ndarray:
    """The cepstrum-prewhitened signal IFFT(X / |X|) of a 1-D real signal (mean removed first). eps (relative to
    the spectrum's largest magnitude) keeps empty bins finite; the result has unit magnitude in every other bin."""
    x = np.asarray(x, dtype=float)
    if x.ndim != 1 or x.size < 4:
        raise ValueError(f"need a 1-D signal with >= 4 samples, got shape {x.shape}")
    spec = np.fft.rfft(x - x.mean())
    mag = np.abs(spec)
    floor = eps * float(mag.max()) if mag.size else 0.0
    spec = np.where(mag > floor, spec / np.maximum(mag, floor), 0.0)
    spec[0] = 0.0
    return np.fft.irfft(spec, n=x.size)


def synchronous_residual(x, period_samples: int) -> np.ndarray:
    """x minus its average over consecutive periods of `period_samples` samples (whole periods only; the samples
    after the last whole period are dropped)."""
    x = np.asarray(x, dtype=float)
    p = int(period_samples)
    if x.ndim != 1 or p < 2 or x.size < 2 * p:
        raise ValueError(f"need a 1-D signal of at least two periods of {period_samples!r} samples, "
                         f"got shape {x.shape}")
    rows = x[:x.size // p * p].reshape(-1, p)
    return (rows - rows.mean(axis=0)).ravel()
