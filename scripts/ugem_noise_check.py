#!/usr/bin/python3
"""Checks the noise sigma that `sphdisc tomogram` assigns to the U Gem spectra against the spectra's
own scatter (docs/observed-data.md, "Noise").  It repeats the ingestion's steps (continuum bands
just beyond +-v_max, quadratic continuum divided out, rms about a quadratic in the bands scaled by
1/sqrt(pixels per bin), sqrt(1 + f) in the line) and measures, per spectrum:
  - the lag-1 and lag-2 correlation of neighbouring native pixels in the continuum bands;
  - the scatter of the continuum bands rebinned to the bin width (what a bin's noise really is);
  - the robust scatter of first differences / sqrt(2) inside the line against the same statistic
    in the continuum bands (the pixel correlation is the same in both, so the ratio carries over
    to the bins).
Usage: ugem_noise_check.py [LIST] [--v-max 1200] [--dv 24]   (from the repository root)"""
import argparse
import os

import numpy as np

C_KMS = 299792.458
LAMBDA0 = 6562.8

ap = argparse.ArgumentParser()
ap.add_argument("list", nargs="?", default="data/observed/ugem99/ugem0all.fas")
ap.add_argument("--v-max", type=float, default=1200.0)
ap.add_argument("--dv", type=float, default=24.0)
a = ap.parse_args()
vlim, dv = a.v_max, a.dv
folder = os.path.dirname(a.list)


def rebin(x, y, edges):
    """Mean over each bin of the piecewise-linear spectrum (the ingestion's rebinning)."""
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(x))])

    def integral(t):
        i = np.searchsorted(x, t, side="right")
        u = t - x[i - 1]
        yt = y[i - 1] + (y[i] - y[i - 1]) * u / (x[i] - x[i - 1])
        return cum[i - 1] + 0.5 * (y[i - 1] + yt) * u

    return (integral(edges[1:]) - integral(edges[:-1])) / np.diff(edges)


def diff_scatter(x):
    d = np.diff(x)
    return 1.4826 * np.median(np.abs(d - np.median(d))) / np.sqrt(2.0)


rows, corr = [], []
edges = np.arange(-vlim, vlim + 1e-9, dv)
centres = 0.5 * (edges[1:] + edges[:-1])
for line in open(a.list):
    f = line.split()
    if not f or f[0].startswith("#"):
        continue
    w, flux = np.loadtxt(os.path.join(folder, f[0]), unpack=True)
    v = (w / LAMBDA0 - 1.0) * C_KMS
    band = (np.abs(v) > vlim + 1.5 * dv) & (np.abs(v) < 2.5 * vlim)
    n = flux / np.polyval(np.polyfit(v[band], flux[band], 2), v) - 1.0
    r = n[band] - np.polyval(np.polyfit(v[band], n[band], 2), v[band])
    s_native = np.sqrt(np.sum(r * r) / (band.sum() - 3))
    step = np.diff(v[band])
    native = np.mean(step[step < 2 * np.median(step)])
    s_assigned = s_native / np.sqrt(max(1.0, dv / native))
    for side in (v[band] < 0, v[band] > 0):
        rr = r[side] - r[side].mean()
        corr.append([np.sum(rr[:-l] * rr[l:]) / np.sum(rr * rr) for l in (1, 2)])
    rebinned = []
    for lo, hi in ((-2.5 * vlim, -vlim - 1.5 * dv), (vlim + 1.5 * dv, 2.5 * vlim)):
        e = np.arange(lo, hi - dv, dv)
        yb = rebin(v, n, e)
        m = 0.5 * (e[1:] + e[:-1])
        rebinned.append(yb - np.polyval(np.polyfit(m, yb, 2), m))
    s_bin = np.std(np.concatenate(rebinned))
    left = (v < -vlim - 1.5 * dv) & (v > -2.5 * vlim)
    right = (v > vlim + 1.5 * dv) & (v < 2.5 * vlim)
    ratio = diff_scatter(n[np.abs(v) < 900]) / np.mean([diff_scatter(n[left]), diff_scatter(n[right])])
    yb = rebin(v, n, edges)
    f3 = np.maximum(0.0, np.convolve(yb, np.ones(3) / 3, "same"))
    s_line = np.mean(s_assigned * np.sqrt(1.0 + f3[np.abs(centres) < 900]))
    rows.append((s_assigned, s_bin, ratio, s_line, s_bin * ratio))

t = np.median(np.array(rows), axis=0)
c = np.median(np.array(corr), axis=0)
print("%d spectra; medians, continuum units per %.0f km/s bin" % (len(rows), dv))
print("native-pixel correlation in the continuum: lag 1 %.2f, lag 2 %.2f" % (c[0], c[1]))
print("continuum: assigned %.4f, rebinned bands scatter %.4f (%.2f x)" % (t[0], t[1], t[1] / t[0]))
print("line / continuum first-difference scatter: %.3f" % t[2])
print("line (|v| < 900 km/s): assigned %.4f, from the data %.4f (assigned %.2f x the data's)"
      % (t[3], t[4], np.median(np.array(rows)[:, 3] / np.array(rows)[:, 4])))
