#!/usr/bin/python3
"""When has a run's accretion rate levelled off?  Reads a run's diagnostics.csv (sphdisc simulate)
and prints, per orbit (2 pi time units), the particles accreted per time unit with its Poisson
error, the injection and ejection rates and the particle count; then the change of the rate over
the last 3 orbits against the Poisson scatter of a one-orbit rate, the criterion used in
docs/observed-data.md: the disc is steady from the first orbit at which
    |rate(orbit k) - rate(orbit k - 3)| < sqrt(counts in orbit k) / (2 pi)
and stays so.  A fit of rate(orbit) = R_inf - a exp(-orbit / tau) over the orbits from the third
on gives the level the rate approaches and its time scale (reported, not used by the criterion).
Usage: accretion_steady.py DIAGNOSTICS.csv   (scipy optional, for the exponential fit)"""
import sys

import numpy as np

path = sys.argv[1] if len(sys.argv) > 1 else "diagnostics.csv"
d = np.genfromtxt(path, delimiter=",", names=True, comments=None, skip_header=1)
t, acc, inj, ej, n = d["time"], d["accreted"], d["injected"], d["ejected"], d["particles"]
P = 2 * np.pi
orbits = int(t[-1] / P + 1e-9)
edges = np.arange(orbits + 1) * P
A, I, E, N = (np.interp(edges, t, x) for x in (acc, inj, ej, n))
counts = np.diff(A)
rate, err = counts / P, np.sqrt(counts) / P
print("orbit    accreted/tu        injected/tu  ejected/tu  particles  change over 3 orbits")
steady_from = None
for k in range(orbits):
    change = rate[k] - rate[k - 3] if k >= 3 else np.nan
    ok = k >= 3 and abs(change) < err[k]
    if ok and steady_from is None:
        steady_from = k
    elif not ok and k >= 3:
        steady_from = None
    print("%2d-%2d  %7.1f +- %4.1f  %8.1f  %9.1f  %9d   %s" % (
        k, k + 1, rate[k], err[k], np.diff(I)[k] / P, np.diff(E)[k] / P, N[k + 1],
        "" if k < 3 else "%+6.1f (%s)" % (change, "within" if ok else "beyond")))
if steady_from is None:
    print("not steady by the end (t = %g, %.1f orbits)" % (t[-1], t[-1] / P))
else:
    print("steady from orbit %d-%d (t = %.1f) to the end" % (steady_from, steady_from + 1, edges[steady_from + 1]))
try:
    from scipy.optimize import curve_fit

    x = np.arange(orbits) + 0.5
    m = x >= 3
    f = lambda x, R, a, tau: R - a * np.exp(-x / tau)
    p, c = curve_fit(f, x[m], rate[m], p0=[rate[-1] * 1.2, rate[-1], 10], sigma=err[m], maxfev=20000)
    e = np.sqrt(np.diag(c))
    print("rate -> R_inf - a exp(-orbit/tau): R_inf %.1f +- %.1f per time unit, tau %.1f +- %.1f orbits;"
          " at the end %.0f%% of R_inf" % (p[0], e[0], p[2], e[2], 100 * rate[-1] / p[0]))
except ImportError:
    pass
