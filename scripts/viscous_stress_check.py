#!/usr/bin/python3
"""How much of the declared Shakura-Sunyaev viscosity the SPH stress of
Eqs. 18-20 delivers on a snapshot's own particles, computed independently of
sphdisc (numpy/scipy, the M4 kernel written out here).

Usage: scripts/viscous_stress_check.py SNAPSHOT.h5 [--alpha-ss A] [--rmin R] [--rmax R]
       scripts/viscous_stress_check.py --synthetic N [--h H]

--synthetic N: instead of a snapshot, N particles placed at random in a disc
(Sigma ~ 1/r on 0.05-0.25, Gaussian in z with H = 0.08 r, c_s = 0.08 v_K) with
the fixed h and SPH densities from the kernel sum: the neighbour number alone
changes with N, at the same h and H / h.

On the particles as they are (positions, SPH densities, sound speeds, h), the
velocity field is replaced by the exact Keplerian one about the primary, so
that the only error left is the SPH estimate's, not the flow's noise:
  - M = -sum_j m_j/rho_j W'(r_ij)/r_ij x_ij x_ij, the gradient of the field
    x (Eq. 18 applied to v = x): the identity where the kernel is well sampled;
  - self, the self term m_i W(0, h_i) as a fraction of rho_i: near 1 the
    density, and so m_j / rho_j in Eqs. 18 and 20, is the particle's own;
  - q_shear, the Eq. 18-19 estimate of sigma_r,phi over the exact r dOmega/dr
    = -1.5 Omega of Keplerian rotation;
  - the viscous couple across radius R: the Eq. 20 pair forces between the
    particles inside R and those outside, r x F summed over the inner ones,
    against the continuum couple G = 2 pi R^3 nu Sigma dOmega/dR (Pringle 1981)
    with nu = alpha_ss c_s H, H = c_s / Omega (docs/physics.md), Sigma and c_s^2
    of the particles in a ring about R. Their ratio is the fraction of the
    declared alpha_ss the stress delivers.
Prints one line per radius and the bulk medians.
"""
import argparse
import sys

import h5py
import numpy as np
from scipy.spatial import cKDTree


def kernel_dw(r, h):
    """dW/dr of the M4 kernel (3-D, support 2h), W = w(q) / (pi h^3)."""
    q = r / h
    dw = np.where(q < 1, -3 * q + 2.25 * q * q, np.where(q < 2, -0.75 * (2 - q) ** 2, 0.0))
    return dw / (np.pi * h ** 4)


def synthetic_disc(n, h):
    rng = np.random.default_rng(1)
    r = 0.05 + 0.20 * rng.random(n)  # uniform in r: Sigma ~ 1/r
    phi = 2 * np.pi * rng.random(n)
    vk = np.sqrt(0.5 / r)
    cs = 0.08 * vk
    x = np.stack([r * np.cos(phi), r * np.sin(phi), (cs * r / vk) * rng.standard_normal(n)], axis=1)
    m = np.full(n, 1.0 / n)
    hh = np.full(n, h)
    rho = m / (np.pi * h ** 3)  # the self term, W(0, h) = 1 / (pi h^3)
    p = cKDTree(x).query_pairs(2 * h, output_type="ndarray")
    q = np.linalg.norm(x[p[:, 0]] - x[p[:, 1]], axis=1) / h
    w = np.where(q < 1, 1 - 1.5 * q * q + 0.75 * q ** 3, 0.25 * (2 - q) ** 3) / (np.pi * h ** 3)
    np.add.at(rho, p[:, 0], m[p[:, 1]] * w)
    np.add.at(rho, p[:, 1], m[p[:, 0]] * w)
    return x, m, rho, cs, hh


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("snapshot", nargs="?")
    ap.add_argument("--synthetic", type=int, default=0)
    ap.add_argument("--h", type=float, default=0.01)
    ap.add_argument("--alpha-ss", type=float, default=1.0)
    ap.add_argument("--rmin", type=float, default=0.06)
    ap.add_argument("--rmax", type=float, default=0.22)
    a = ap.parse_args()
    if a.synthetic:
        x, m, rho, cs, h = synthetic_disc(a.synthetic, a.h)
        q = 1.0
        a.snapshot = f"synthetic disc of {a.synthetic} particles"
    elif not a.snapshot:
        sys.exit("viscous_stress_check.py: give a snapshot or --synthetic N")
    else:
        try:
            f = h5py.File(a.snapshot, "r")
            g = f["PartType0"]
            x = g["Coordinates"][:]
            m = g["Masses"][:]
            rho = g["Density"][:]
            cs = g["SoundSpeed"][:]
            h = g["SmoothingLength"][:] if "SmoothingLength" in g else np.full(len(m), f["Header"].attrs["SmoothingLength"])
            q = float(f["Header"].attrs["MassRatio"])
        except (OSError, KeyError) as e:
            sys.exit(f"{a.snapshot}: not a sphdisc snapshot with PartType0 Coordinates, Masses, Density, "
                     f"SoundSpeed ({e})")
    m1 = 1.0 / (1.0 + q)
    n = len(m)
    rxy = np.hypot(x[:, 0], x[:, 1])
    omega = np.sqrt(m1 / np.maximum(rxy, 1e-6) ** 3)
    # Keplerian velocity about the primary, inertial: the rotating frame adds a
    # solid-body rotation, which has no shear.
    v = np.stack([-omega * x[:, 1], omega * x[:, 0], np.zeros(n)], axis=1)
    nu = a.alpha_ss * cs * cs / omega

    tree = cKDTree(x)
    pairs = tree.query_pairs(2 * h.max(), output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    d = x[i] - x[j]
    r = np.linalg.norm(d, axis=1)
    keep = r > 0
    i, j, d, r = i[keep], j[keep], d[keep], r[keep]
    # Gradients at h_i (for i's sums) and at h_j (for j's), as sphdisc does
    # with adaptive h; they are the same with the paper's fixed h.
    fi = kernel_dw(r, h[i]) / r
    fj = kernel_dw(r, h[j]) / r

    # Eq. 18 for v = x and for the Keplerian field, and the neighbour count.
    M = np.zeros((n, 3, 3))
    V = np.zeros((n, 3, 3))
    nn = np.zeros(n)
    np.add.at(nn, i, r < 2 * h[i])
    np.add.at(nn, j, r < 2 * h[j])
    for a_ in range(3):
        for b in range(3):
            # i's sum: m_j/rho_j (x_j - x_i)_a dW_b with dW = f_i d, d = x_i - x_j.
            np.add.at(M[:, a_, b], i, -(m[j] / rho[j]) * d[:, a_] * fi * d[:, b])
            np.add.at(M[:, a_, b], j, -(m[i] / rho[i]) * d[:, a_] * fj * d[:, b])
            dv = v[j, a_] - v[i, a_]
            np.add.at(V[:, a_, b], i, (m[j] / rho[j]) * dv * fi * d[:, b])
            np.add.at(V[:, a_, b], j, (m[i] / rho[i]) * (-dv) * fj * (-d[:, b]))
    self_frac = m / (np.pi * h ** 3) / rho
    tr = np.trace(V, axis1=1, axis2=2)
    sigma = V + np.transpose(V, (0, 2, 1)) - (2.0 / 3.0) * tr[:, None, None] * np.eye(3)
    er = np.stack([x[:, 0], x[:, 1], np.zeros(n)], axis=1) / np.maximum(rxy, 1e-9)[:, None]
    ep = np.stack([-er[:, 1], er[:, 0], np.zeros(n)], axis=1)
    s_rp = np.einsum("na,nab,nb->n", er, sigma, ep)
    q_shear = s_rp / (-1.5 * omega)

    # Eq. 20: the stress over rho^2, S = rho nu sigma / rho^2; the pair force
    # on i, F_ij = m_i m_j (S_i . grad W(h_i) + S_j . grad W(h_j)).
    S = (nu / rho)[:, None, None] * sigma
    F = m[i, None] * m[j, None] * (np.einsum("nab,nb->na", S[i], fi[:, None] * d) +
                                   np.einsum("nab,nb->na", S[j], fj[:, None] * d))
    print(f"# {a.snapshot}: N = {n}, h = {np.median(h):.4g} (median), alpha_ss = {a.alpha_ss}")
    print("# R  count  neighbours  H/h  self  M_xx  M_yy  M_zz  q_shear  G_sph/G_continuum")
    edges = np.arange(a.rmin, a.rmax + 1e-9, 0.02)
    rows = []
    for R in edges:
        ring = (rxy > R - 0.01) & (rxy < R + 0.01)
        if ring.sum() < 20:
            continue
        inner_i, inner_j = rxy[i] < R, rxy[j] < R
        cross_i = inner_i & ~inner_j  # i inside, j outside: force F on i
        cross_j = inner_j & ~inner_i  # j inside: force -F on j
        tz = (x[i[cross_i], 0] * F[cross_i, 1] - x[i[cross_i], 1] * F[cross_i, 0]).sum()
        tz -= (x[j[cross_j], 0] * F[cross_j, 1] - x[j[cross_j], 1] * F[cross_j, 0]).sum()
        sig = m[ring].sum() / (np.pi * ((R + 0.01) ** 2 - (R - 0.01) ** 2))
        c2 = np.average(cs[ring] ** 2, weights=m[ring])
        om = np.sqrt(m1 / R ** 3)
        G = 2 * np.pi * R ** 3 * (a.alpha_ss * c2 / om) * sig * (-1.5 * om / R)
        H = np.sqrt(c2) / om
        row = (R, ring.sum(), np.median(nn[ring]), H / np.median(h[ring]), np.median(self_frac[ring]),
               np.median(M[ring, 0, 0]),
               np.median(M[ring, 1, 1]), np.median(M[ring, 2, 2]), np.median(q_shear[ring]), tz / G)
        rows.append(row)
        print("%.3f %5d %5.1f %5.2f %5.2f %6.3f %6.3f %6.3f %6.3f %6.3f" % row)
    rows = np.array(rows)
    med = np.median(rows, axis=0)
    print("median: neighbours %.1f  H/h %.2f  self %.2f  M_xx %.3f  M_yy %.3f  M_zz %.3f  q_shear %.3f  G ratio %.3f"
          % tuple(med[2:]))


if __name__ == "__main__":
    main()
