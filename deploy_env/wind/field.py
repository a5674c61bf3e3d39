"""The air velocity field read by the compiled dynamics: layout of the packed wind vector ``W``.

``W`` (float64) describes the wind of one episode; its fixed part is the table ``WIND_ROWS``
below (offsets ``WIND.<name>``), followed by the turbulence samples at ``WIND.TURB``.  Axes: +north
is a backwind (launch is toward north), +east a sidewind from the port side.  The gust is a
"1-cosine" bump ``w = (w_m/2) (1 - cos(pi x/d_m))`` for ``0 <= x <= 2 d_m``, zero elsewhere: the
MIL-F-8785C discrete-gust ramp over d_m, followed by its mirror image (the rise-and-fall shape of
14 CFR 25.341), so the wind returns to its mean.  Turbulence: n samples (n x 3, row-major) in N at
t = k * interval, linearly interpolated, the last one held after the end (frozen turbulence,
Taylor's hypothesis: a time series along the flight path).

The field is uniform over the aircraft (a 1.4 m span against gust and turbulence scales of
tens to hundreds of metres); it depends on time and on the distance flown north.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from deploy_env.layout import packed_layout

WIND_ROWS = (
    ("MEAN", 3, "m/s", "mean wind in N (north, east, down)"),
    ("GUST", 3, "m/s", "1-cosine gust peak vector in N"),
    ("GUST_X0", 1, "m", "gust start, distance travelled north from the launch point"),
    ("GUST_DM", 1, "m", "gust half-length d_m (0: no gust)"),
    ("TURB_DT", 1, "s", "turbulence sample interval (0: no turbulence)"),
    ("TURB_N", 1, "count", "number n of turbulence samples that follow"),
)
_BASE, NW_BASE = packed_layout("WIND_BASE", WIND_ROWS)
# the n x 3 turbulence samples (row-major, m/s in N) follow the fixed part at offset TURB
WIND = namedtuple("WIND", (*_BASE._fields, "TURB"))(*_BASE, NW_BASE)


def wind_vector(mean=(0.0, 0.0, 0.0), gust=None, turbulence=None) -> np.ndarray:
    """Pack a wind into ``W``.

    ``gust``: ``(peak_vector_N, start_distance_m, half_length_m)`` or None.
    ``turbulence``: ``(interval_s, samples (n, 3))`` or None.
    """
    n = 0 if turbulence is None else int(np.asarray(turbulence[1]).shape[0])
    w = np.zeros(NW_BASE + 3 * n)
    w[WIND.MEAN : WIND.MEAN + 3] = np.asarray(mean, dtype=float)
    if gust is not None:
        peak, x0, dm = gust
        w[WIND.GUST : WIND.GUST + 3] = np.asarray(peak, dtype=float)
        w[WIND.GUST_X0] = float(x0)
        w[WIND.GUST_DM] = float(dm)
    if turbulence is not None:
        interval, samples = turbulence
        samples = np.asarray(samples, dtype=float)
        if samples.ndim != 2 or samples.shape[1] != 3:
            raise ValueError(f"turbulence samples must have shape (n, 3), got {samples.shape}")
        if not (float(interval) > 0.0):
            raise ValueError(f"turbulence interval must be > 0 s, got {interval!r}")
        w[WIND.TURB_DT] = float(interval)
        w[WIND.TURB_N] = n
        w[WIND.TURB :] = samples.ravel()
    if not _all_finite(w):
        raise ValueError("wind must be finite (mean, gust and turbulence samples)")
    return w


@njit(cache=True)
def _all_finite(w):
    """``np.all(np.isfinite(w))`` of a 1-D array, without numpy's reduction machinery (a
    sixth of a reset's packing of the wind)."""
    for v in w:
        if not math.isfinite(v):
            return False
    return True


@njit(cache=True, inline="always")
def wind_at(W, t, x_north, out):
    """Air velocity in N at time ``t`` (s) and distance ``x_north`` (m) into ``out`` (3,)."""
    out[0] = W[WIND.MEAN]
    out[1] = W[WIND.MEAN + 1]
    out[2] = W[WIND.MEAN + 2]
    dm = W[WIND.GUST_DM]
    if dm > 0.0:
        s = x_north - W[WIND.GUST_X0]
        if s > 0.0 and s < 2.0 * dm:
            shape = 0.5 * (1.0 - math.cos(math.pi * s / dm))
            out[0] += W[WIND.GUST] * shape
            out[1] += W[WIND.GUST + 1] * shape
            out[2] += W[WIND.GUST + 2] * shape
    dt = W[WIND.TURB_DT]
    if dt > 0.0:
        n = int(W[WIND.TURB_N])
        pos = t / dt
        if pos <= 0.0:
            k = 0
            a = 0.0
        elif pos >= n - 1:
            k = n - 1
            a = 0.0
        else:
            k = int(pos)
            a = pos - k
        for j in range(3):
            lo = W[WIND.TURB + 3 * k + j]
            if a > 0.0:
                hi = W[WIND.TURB + 3 * (k + 1) + j]
                out[j] += lo + a * (hi - lo)
            else:
                out[j] += lo
