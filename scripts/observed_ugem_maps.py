#!/usr/bin/python3
"""Measures what docs/observed-data.md states about U Gem's Doppler maps, from map FITS written by
`sphdisc tomogram` (axes VX, VY in km/s): the ring about the white dwarf at (0, -K1) (radius of
the azimuthal-mean peak and its half-maximum radii), the ring's brightness in 30-degree sectors,
and the emission at the secondary (0, +K2).  Usage: observed_ugem_maps.py MAP.fits [...]"""
import sys

import numpy as np
from astropy.io import fits

K1, Q = 107.0, 0.35
K2 = K1 / Q
for path in sys.argv[1:]:
    h = fits.open(path)[0]
    d, n = h.data, h.data.shape[0]
    v = h.header["CRVAL1"] + h.header["CDELT1"] * np.arange(n)
    dv = h.header["CDELT1"]
    VX, VY = np.meshgrid(v, v)
    R = np.hypot(VX, VY + K1)
    az = np.degrees(np.arctan2(VY + K1, VX)) % 360  # 0 = +Vx, 90 = +Vy (towards the secondary)
    near_secondary = np.hypot(VX, VY - K2) < 150
    edges = np.arange(0, 1200, dv)
    prof = np.array([d[(R >= a) & (R < a + dv) & ~near_secondary].mean() for a in edges])
    k = int(np.argmax(prof))
    half = 0.5 * prof[k]
    inner = edges[:k][prof[:k] < half]
    outer = edges[k:][prof[k:] < half]
    r_in = inner[-1] + dv if len(inner) else float("nan")
    r_out = outer[0] if len(outer) else float("nan")
    print(f"{path}: ring peak {edges[k] + dv / 2:.0f} km/s, half maximum {r_in:.0f}-{r_out:.0f} km/s")
    ring = (np.abs(R - (edges[k] + dv / 2)) < 150) & ~near_secondary
    mean = d[ring].mean()
    sectors = [d[ring & (az >= a) & (az < a + 30)].mean() / mean for a in range(0, 360, 30)]
    print("  ring sectors (azimuth about (0,-K1), 0 = +Vx, 90 = +Vy), relative to the ring mean:")
    print("   " + " ".join(f"{a:3d}:{s:.2f}" for a, s in zip(range(0, 360, 30), sectors)))
    sec = np.hypot(VX, VY - K2) < 100
    i = np.argmax(np.where(sec, d, -np.inf))
    print(f"  secondary: mean within 100 km/s of (0, +K2) / ring mean = {d[sec].mean() / mean:.2f}; "
          f"brightest pixel ({VX.flat[i]:.0f}, {VY.flat[i]:.0f}) km/s = {d.flat[i] / mean:.2f} x ring mean")
