"""Irregular waves: a JONSWAP sea state as a sum of seeded random-phase components.

The spectrum is wavespectra's (``wavespectra.construct.frequency.jonswap``, Hasselmann et al.
1973, the form of DNV-RP-C205 Sec. 3.5.5: σ = 0.07 below the peak and 0.09 above, γ the peak
enhancement; γ = 1 is Pierson–Moskowitz), scaled by wavespectra so that 4√m0 = Hs over the
discretised band. Directional spreading is the cos-2s law (Cartwright's, also wavespectra's:
D(θ) ∝ cos^{2s}((θ − θ_m)/2)). Install with ``pip install "inertial_dr[marine]"``.

The sea is a sum of N·M regular components (N frequencies × M directions)

    ζ(t) = Σ_ij a_ij cos(ω_i t + ε_ij),   a_ij = sqrt(2 S(ω_i) D(θ_j) Δω Δθ),

at the ship's motion centre (zero forward speed, so the encounter frequency is ω). The band
[ω_p / 3, 4 ω_p] is cut into N equal bins; each component's frequency is drawn uniformly inside its
bin and its phase ε uniformly in [0, 2π), both from ``seed``, so a record does not repeat; the
amplitudes are scaled so that Σ a²/2 = Hs²/16 exactly (the band holds all but ≈ 0.5 % of a JONSWAP
spectrum's energy).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from inertial_dr.core.checks import check_int, check_number
from inertial_dr.core.errors import ConfigurationError

#: The band as multiples of the peak frequency.
BAND = (1.0 / 3.0, 4.0)
#: The largest Hs a sea state may have, m: above the largest significant wave height measured,
#: 19 m (a North Atlantic buoy, 4 February 2013; WMO's record).
MAX_HS_M = 20.0
#: The longest Tp, s: beyond the longest ocean swell (periods of 25 s and more are rare; the
#: scatter diagrams of DNV-RP-C205 end at Tz 18.5 s, Tp ≈ 24 s).
MAX_TP_S = 30.0
#: Standard gravity, m/s².
G = 9.80665


def limiting_steepness(tp_s: float) -> float:
    """The steepest sea of peak period Tp, as its average steepness S_p = 2π Hs / (g Tp²): 1/15 up
    to Tp = 8 s, 1/25 from 15 s, linear between (DNV-RP-C205 (2010) Sec. 3.5.5.4); steeper
    waves break.

    Parameters
    ----------
    tp_s : float
        Tp, s.

    Returns
    -------
    float
    """
    share = min(max((tp_s - 8.0) / (15.0 - 8.0), 0.0), 1.0)
    return 1.0 / 15.0 + share * (1.0 / 25.0 - 1.0 / 15.0)
#: A sea of more components (frequencies × directions) is refused: the ship's motion is summed
#: over times × components at once (8193 × 5000 complex values, 0.6 GiB, per chunk of a run).
MAX_WAVE_COMPONENTS = 5000


@dataclass(frozen=True)
class SeaState:
    """A short-term sea state (SI units; the heading is the waves' direction of travel).

    Parameters
    ----------
    hs_m : float
        Significant wave height Hs = 4√m0, m (> 0, at most [`MAX_HS_M`][inertial_dr.bases.waves.MAX_HS_M], and no steeper than
        [`limiting_steepness`][inertial_dr.bases.waves.limiting_steepness] allows at ``tp_s``).
    tp_s : float
        Spectral peak period Tp, s (> 0, at most [`MAX_TP_S`][inertial_dr.bases.waves.MAX_TP_S]).
    gamma : float
        JONSWAP peak enhancement γ ≥ 1 (3.3: the North Sea mean; 1: Pierson–Moskowitz).
    heading_rad : float
        Mean direction the waves travel, relative to the ship's x axis (the bow), counter-
        clockwise about z up: 0 following seas, π head seas, π/2 waves travelling to port.
    spreading_s : float
        The cos-2s exponent s (> 0), or 0 for long-crested seas (one direction).
    n_frequencies : int
        Frequency components N (N·M at most [`MAX_WAVE_COMPONENTS`][inertial_dr.bases.waves.MAX_WAVE_COMPONENTS]).
    n_directions : int
        Directions M when spread (odd, so one lies on the mean); 1 when long-crested.
    seed : int
        Seeds the frequencies within their bins and the phases.
    """

    hs_m: float
    tp_s: float
    gamma: float = 3.3
    heading_rad: float = math.pi
    spreading_s: float = 0.0
    n_frequencies: int = 200
    n_directions: int = 1
    seed: int = 0

    def __post_init__(self):
        hs, tp = check_number(self.hs_m, "hs_m", positive=True), check_number(self.tp_s, "tp_s", positive=True)
        if hs > MAX_HS_M:
            raise ConfigurationError(f"hs_m must be <= {MAX_HS_M:g} m (above the largest significant wave height "
                                     f"measured, 19 m), got {hs:g}")
        if tp > MAX_TP_S:
            raise ConfigurationError(f"tp_s must be <= {MAX_TP_S:g} s (beyond the longest ocean swell), got {tp:g}")
        steepness, limit = 2.0 * math.pi * hs / (G * tp**2), limiting_steepness(tp)
        if steepness > limit:
            raise ConfigurationError(f"Hs {hs:g} m with Tp {tp:g} s is steeper than a sea can be: 2 pi Hs / (g Tp^2) = "
                                     f"{steepness:.3g} > {limit:.3g}, the limiting steepness of DNV-RP-C205 (2010) "
                                     f"Sec. 3.5.5.4 at Tp {tp:g} s")
        if check_number(self.gamma, "gamma") < 1.0:
            raise ConfigurationError(f"gamma must be >= 1 (1: Pierson-Moskowitz), got {self.gamma!r}")
        check_number(self.heading_rad, "heading_rad")
        if check_number(self.spreading_s, "spreading_s") < 0:
            raise ConfigurationError(f"spreading_s must be >= 0 (0: long-crested), got {self.spreading_s!r}")
        n = check_int(self.n_frequencies, "n_frequencies", minimum=2)
        m = check_int(self.n_directions, "n_directions", minimum=1)
        if n * m > MAX_WAVE_COMPONENTS:
            raise ConfigurationError(f"a sea of n_frequencies {n} x n_directions {m} = {n * m} wave components; "
                                     f"at most {MAX_WAVE_COMPONENTS} are allowed")
        if self.spreading_s == 0 and m != 1:
            raise ConfigurationError(f"a long-crested sea (spreading_s = 0) has n_directions = 1, got {m}")
        if self.spreading_s > 0 and (m < 3 or m % 2 == 0):
            raise ConfigurationError(f"a spread sea needs an odd n_directions >= 3, got {m}")
        check_int(self.seed, "seed", minimum=0)

    @property
    def omega_peak(self) -> float:
        """ω_p = 2π / Tp, rad/s."""
        return 2.0 * math.pi / self.tp_s


@dataclass(frozen=True, eq=False)
class WaveComponents:
    """The regular components of a realised sea (one entry per component, flattened).

    Parameters
    ----------
    omega : numpy.ndarray, shape (K,)
        Frequencies, rad/s.
    direction : numpy.ndarray, shape (K,)
        Directions of travel relative to the bow, rad.
    amplitude : numpy.ndarray, shape (K,)
        Amplitudes a, m.
    phase : numpy.ndarray, shape (K,)
        Phases ε, rad.
    """

    omega: np.ndarray
    direction: np.ndarray
    amplitude: np.ndarray
    phase: np.ndarray

    def elevation(self, t) -> np.ndarray:
        """ζ(t) at the motion centre.

        Parameters
        ----------
        t : array_like, shape (T,)
            Times, s.

        Returns
        -------
        numpy.ndarray, shape (T,)
            m.
        """
        t = np.asarray(t, dtype=float)
        return np.cos(np.outer(t, self.omega) + self.phase) @ self.amplitude

    @property
    def m0(self) -> float:
        """The components' variance Σ a²/2, m²."""
        return float(0.5 * self.amplitude @ self.amplitude)


def wave_library():
    """wavespectra (the ``[marine]`` extra), imported, or a clear error where it is missing.

    Returns
    -------
    module
        ``wavespectra``, with ``construct.frequency`` and ``construct.direction`` loaded.

    Raises
    ------
    ConfigurationError
        wavespectra is not installed.
    """
    try:
        import wavespectra
        import wavespectra.construct.direction
        import wavespectra.construct.frequency  # noqa: F401 - loads the submodule
    except ImportError:  # pragma: no cover - the [marine] extra
        raise ConfigurationError('sea states need wavespectra: pip install "inertial_dr[marine]"') from None
    return wavespectra


def jonswap(omega, hs_m: float, tp_s: float, gamma: float) -> np.ndarray:
    """The JONSWAP spectral density S(ω) on a grid, scaled so that 4√(Σ S Δω) = Hs on it
    (wavespectra; see the module note).

    Parameters
    ----------
    omega : array_like, shape (N,)
        Increasing frequencies, rad/s.
    hs_m, tp_s, gamma : float
        Hs (m), Tp (s) and γ.

    Returns
    -------
    numpy.ndarray, shape (N,)
        S(ω), m² s / rad.

    Raises
    ------
    ConfigurationError
        wavespectra is not installed.
    """
    ws_jonswap = wave_library().construct.frequency.jonswap
    omega = np.asarray(omega, dtype=float)
    freq_hz = omega / (2.0 * math.pi)
    # E(f) in m²/Hz; S(ω) = E(f) / 2π
    return np.asarray(ws_jonswap(freq_hz, fp=1.0 / tp_s, gamma=gamma, hs=hs_m).values) / (2.0 * math.pi)


def spreading_weights(directions, mean_rad: float, s: float) -> np.ndarray:
    """cos-2s weights D(θ_j)Δθ of equally spaced directions, summing to 1 (wavespectra's
    Cartwright spreading with its directional spread σ_θ = sqrt(2 / (s + 1))).

    Parameters
    ----------
    directions : array_like, shape (M,)
        Equally spaced directions covering the circle, rad.
    mean_rad : float
        Mean direction θ_m, rad.
    s : float
        Spreading exponent s > 0.

    Returns
    -------
    numpy.ndarray, shape (M,)
    """
    cartwright = wave_library().construct.direction.cartwright
    spread_deg = math.degrees(math.sqrt(2.0 / (s + 1.0)))
    g = np.asarray(cartwright(np.degrees(np.asarray(directions, dtype=float)) % 360.0,
                              math.degrees(mean_rad) % 360.0, spread_deg).values)
    return g / g.sum()


def realise(sea: SeaState) -> WaveComponents:
    """The seeded components of ``sea`` (see the module note).

    Parameters
    ----------
    sea : SeaState

    Returns
    -------
    WaveComponents
        K = n_frequencies · n_directions components.
    """
    rng = np.random.default_rng(sea.seed)
    lo, hi = BAND[0] * sea.omega_peak, BAND[1] * sea.omega_peak
    n = sea.n_frequencies
    d_omega = (hi - lo) / n
    omega = lo + d_omega * (np.arange(n) + rng.uniform(0.0, 1.0, n))
    s_omega = jonswap(omega, sea.hs_m, sea.tp_s, sea.gamma)
    s_omega *= sea.hs_m**2 / 16.0 / (s_omega.sum() * d_omega)  # Σ a²/2 = m0 = Hs²/16 exactly
    if sea.spreading_s == 0:
        directions, weights = np.array([sea.heading_rad]), np.array([1.0])
    else:
        m = sea.n_directions
        directions = sea.heading_rad + 2.0 * math.pi * (np.arange(m) - m // 2) / m
        weights = spreading_weights(directions, sea.heading_rad, sea.spreading_s)
    amplitude = np.sqrt(2.0 * np.outer(s_omega * d_omega, weights)).ravel()
    phase = rng.uniform(0.0, 2.0 * math.pi, amplitude.size)
    return WaveComponents(np.repeat(omega, directions.size), np.tile(directions, n), amplitude, phase)


def significant_height(elevation) -> float:
    """Hs = 4√m0 of a record, m0 its variance.

    Parameters
    ----------
    elevation : array_like, shape (T,)
        ζ(t), m.

    Returns
    -------
    float
        m.
    """
    return 4.0 * float(np.std(np.asarray(elevation, dtype=float)))
