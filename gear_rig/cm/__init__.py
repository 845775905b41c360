"""Reference condition-monitoring toolkit (numpy/scipy only; no I/O, no plots, no ROS).

In the shape of scipy.signal: functions take arrays plus ``fs`` (Hz) or samples per revolution and return
arrays, floats or small frozen dataclasses. Each indicator's definition and source is in its docstring.

- order tracking: `tacho_pulse_times`, `angular_resample` (-> `AngleSignal`), `samples_per_rev_for`
- TSA and derived signals: `tsa`, `regular_signal`, `difference_signal`, `residual_signal`
- indicators: `rms`, `kurtosis`, `crest_factor`, `fm0`, `fm4`, `m6a`, `m8a`, `na4` (`NA4Trend`), `ser`,
  `tsa_indicators`, `signal_indicators`
- spectra: `amplitude_spectrum`, `order_spectrum`, `envelope`, `envelope_spectrum`
- spectral kurtosis: `spectral_kurtosis`, `fast_kurtogram` (-> `Kurtogram`)
- discrete/random separation: `cepstral_prewhitening`, `synchronous_residual`
- per-shaft records of a run: `shaft_records` (-> `ShaftRecord`)
- planetary stages: `planet_tsa`, `sun_tsa` (-> `GearAverage`, windowed at planet passes), `planetary_fault_frequencies`
"""

from gear_rig.cm.indicators import (
    SIGNAL_INDICATORS,
    TSA_INDICATORS,
    NA4Trend,
    crest_factor,
    fm0,
    fm4,
    kurtosis,
    m6a,
    m8a,
    na4,
    residual_variance,
    rms,
    ser,
    signal_indicators,
    tsa_indicators,
)
from gear_rig.cm.kurtogram import Kurtogram, fast_kurtogram, kurtogram_levels, spectral_kurtosis
from gear_rig.cm.order import AngleSignal, angular_resample, samples_per_rev_for, shaft_angle_rev, tacho_pulse_times
from gear_rig.cm.planetary import GearAverage, planet_tsa, sun_tsa
from gear_rig.cm.planetary import fault_frequencies as planetary_fault_frequencies
from gear_rig.cm.records import ShaftRecord, shaft_records
from gear_rig.cm.separation import cepstral_prewhitening, synchronous_residual
from gear_rig.cm.spectra import amplitude_spectrum, envelope, envelope_spectrum, order_spectrum
from gear_rig.cm.tsa import difference_signal, mesh_harmonic_amplitudes, regular_signal, residual_signal, tsa

__all__ = ["SIGNAL_INDICATORS", "TSA_INDICATORS", "AngleSignal", "GearAverage", "Kurtogram", "NA4Trend", "ShaftRecord",
           "amplitude_spectrum", "angular_resample", "cepstral_prewhitening", "crest_factor", "difference_signal",
           "envelope", "envelope_spectrum", "fast_kurtogram", "fm0", "fm4", "kurtogram_levels", "kurtosis", "m6a",
           "m8a", "mesh_harmonic_amplitudes", "na4", "order_spectrum", "planet_tsa", "planetary_fault_frequencies",
           "regular_signal", "residual_signal", "residual_variance", "rms", "samples_per_rev_for", "ser",
           "shaft_angle_rev", "shaft_records", "signal_indicators", "spectral_kurtosis", "sun_tsa",
           "synchronous_residual", "tacho_pulse_times", "tsa", "tsa_indicators"]
