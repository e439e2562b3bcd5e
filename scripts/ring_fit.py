#!/usr/bin/python3
"""Fit the kinematic viscosity of a spreading-ring run (Lynden-Bell & Pringle 1974).

Reads the snapshots of one `sphdisc simulate` run of a ring scene (point mass 1,
R0 = radius), compares each snapshot's cumulative mass profile with that of

    Sigma(x, tau) = M / (pi R0^2) tau^-1 x^-1/4 exp(-(1 + x^2)/tau) I_1/4(2x/tau),
    tau_k = tau_s + 12 nu (t_k - t_s) / R0^2,          x = R / R0,

or, with --power n, of the Green's function of nu = nu(R0) x^n (n = 1.5 for the
Shakura-Sunyaev law at uniform c_s; sphdisc/analytic.hpp), m = 1 - n/2, tau_m = m^2 tau:

    Sigma = m M / (pi R0^2) tau_m^-1 x^-(n+1/4) exp(-(1 + x^2m)/tau_m) I_1/(4m)(2 x^m / tau_m),

fitted jointly to every snapshot with t >= --t-start, by least squares in (tau_s, nu):
tau_s, the first fitted snapshot's tau, absorbs the initial offset (the start
transient, the pressure widening), so nu is measured from the evolution alone.
Each snapshot's own best tau is printed too (its slope in t is 12 nu / R0^2).

  /usr/bin/python3 scripts/ring_fit.py OUT_DIR [--t-start 1.0] [--nu 1e-4] [--power 1.5]
"""
import argparse
import glob
import sys

import h5py
import numpy as np
from scipy.optimize import least_squares, minimize_scalar
from scipy.special import ive


def sigma_lbp(R, tau, R0, M, n=0.0):
    x = R / R0
    m = 1.0 - 0.5 * n
    tm = m * m * tau
    X = x**m
    z = 2.0 * X / tm
    # exp(-(1+X^2)/tm) I(z) = exp(-(1-X)^2/tm) ive(z): finite at small tau.
    return m * M / (np.pi * R0**2) / tm * x ** -(n + 0.25) * np.exp(-(1.0 - X) ** 2 / tm) * ive(0.25 / m, z)


def read(path):
    with h5py.File(path, "r") as f:
        t = float(f["Header"].attrs["Time"])
        x = f["PartType0/Coordinates"][...]  # code units (to_cgs is an attribute)
        m = f["PartType0/Masses"][...]
    return t, x, m


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[1])
    ap.add_argument("out")
    ap.add_argument("--t-start", type=float, default=0.0, help="first snapshot time fitted")
    ap.add_argument("--nu", type=float, default=0.0, help="declared nu (for the ratio printed)")
    ap.add_argument("--R0", type=float, default=1.0)
    ap.add_argument("--power", type=float, default=0.0, help="n of nu ~ R^n (0: constant nu; 1.5: alpha law)")
    a = ap.parse_args()

    files = sorted(glob.glob(a.out + "/snapshot_*.h5"))
    if not files:
        sys.exit(f"{a.out}: no snapshot_*.h5")
    # The cumulative mass M(<R) / M at each particle's radius, (k + 1/2) / N for
    # the k-th innermost, against the model's: no annuli (binning a layout of
    # circles aliases with the annuli), every particle a sample point.
    grid = np.linspace(1e-3, 4.0 * a.R0, 8001)

    def cdf_model(R, tau):
        f = sigma_lbp(grid, tau, a.R0, 1.0, a.power) * 2 * np.pi * grid
        c = np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(grid))])
        return np.interp(R, grid, c / c[-1])

    snaps = []
    for fpath in files:
        t, x, m = read(fpath)
        if t < a.t_start - 1e-9:
            continue
        R = np.sort(np.hypot(x[:, 0], x[:, 1]))
        # equal masses: the CDF steps are 1/N each
        snaps.append((t, R, (np.arange(R.size) + 0.5) / R.size))
    if len(snaps) < 2:
        sys.exit(f"{a.out}: fewer than two snapshots at t >= {a.t_start}")
    t_s = snaps[0][0]

    def tau_of(t, p):
        return p[0] + 12.0 * p[1] * (t - t_s) / a.R0**2

    def resid(p):
        return np.concatenate([(F - cdf_model(R, tau_of(t, p))) / np.sqrt(R.size) for t, R, F in snaps])

    # Each snapshot alone: its best tau (1-D least squares).
    taus = []
    for t, R, F in snaps:
        r = minimize_scalar(lambda tau: np.sum((F - cdf_model(R, tau)) ** 2),
                            bounds=(1e-4, 1.0), method="bounded", options={"xatol": 1e-7})
        taus.append(r.x)
    taus = np.array(taus)
    ts = np.array([s[0] for s in snaps])
    slope = np.polyfit(ts, taus, 1)[0]
    guess = [taus[0], max(slope * a.R0**2 / 12.0, 1e-7)]
    fit = least_squares(resid, guess, x_scale=[1e-3, 1e-5], xtol=1e-12, ftol=1e-12)
    tau_s, nu = fit.x
    rms = np.sqrt(np.sum(fit.fun**2) / len(snaps))  # of F(R), over all particles and snapshots
    for t, tau in zip(ts, taus):
        print(f"t {t:8.3f}  tau(best) {tau:.5f}  tau(joint fit) {tau_of(t, fit.x):.5f}")
    print(f"nu from tau(t) slope: {slope * a.R0**2 / 12:.4e}")
    ratio = f"  ({nu / a.nu:.3f} x declared)" if a.nu > 0 else ""
    print(f"joint fit: tau_s {tau_s:.5f} at t {t_s:.3f}, nu {nu:.4e}{ratio}, rms of F(R) about the fit {rms:.4f}")


if __name__ == "__main__":
    main()
