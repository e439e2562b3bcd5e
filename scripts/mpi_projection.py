#!/usr/bin/env python3
"""Projected parallel efficiency of a spread run (docs/performance.md,
"Processes": the projection). A bulk-synchronous step on P processes, the
domains as built (global steps, fixed h):

  T_P = (1 + imbalance) (t_1 n + t_x (n + H)) + t_cell C + T_net,   n = N / P,
  T_net = 3 * 2 log2(P) alpha + 5 (P - 1) alpha + (H (80 + 24) + m 232) / beta,
  E = t_1 N / (P T_P),

with the halo H of a domain of N / P particles of the bench disc
(bench/disc_fixture.hpp) one kernel support (2h) deep, copied with the fields the
passes read (80 bytes: position, velocity, mass, h, id, key) and sent its
densities (24 bytes) between the passes, its own densities and
forces not computed; m the particles that migrate per step, and C the cells of
the neighbour grid each process lays out over the whole run's box. Three small
all-reduces a step (the bounds, count and costs; the time-step; accretion and
ejection), two all-to-alls of counts and three all-to-allvs (migration, halo,
the densities' refresh) with every other process. Every input is named below
with where it comes from.

  /usr/bin/python3 scripts/mpi_projection.py
"""
import math

# ---- measured on this machine (docs/performance.md, strong scaling) ------------
T1_SMALL = 1.46e-6   # s per particle-step, one process, N = 1e5 (median of 3 runs, 07:51-07:53 UTC)
T1_LARGE = 1.86e-6   # s per particle-step, one process, N = 1e6, median of 3 (used for N >= 1e6)
# CPU of exchange() + finish() outside MPI (halo selection, packing, sorting,
# the permutations, the grid build) per local (owned + halo) particle-step, 2 processes.
TX_SMALL = 0.36e-6   # N = 1e5
TX_LARGE = 0.47e-6   # N = 1e6
MIGRATED = 0.0015    # particles migrating per step / owned (0.13% measured)
BYTES = 232          # bytes per migrating particle (every field)
HALO_BYTES = 80      # bytes per halo copy (position, velocity, mass, h, id, order_key)
REFRESH = 24         # bytes per halo particle after the density pass (density, pressure, sound speed)
IMBALANCE = 0.05     # rebalanced above 10%; measured 0.3-5.5% (disc), 3-12% (default scene)
# The halos measured (the domains' Morton cut of coarse cells one support wide
# is ragged) over the shell below: 0.40 and 0.51 at P = 2 (one cut through the
# disc, its rims not shared), 0.90 and 1.14 at P = 4, 1.07 and 1.26 at P = 8
# (1e5 and 1e6). The largest, taken for every P.
HALO_EXCESS = 1.26
# ---- assumed ---------------------------------------------------------------------
ALPHA = 1.5e-6       # s, MPI latency of 100 Gb/s InfiniBand (EDR/HDR100 class)
LINK = 12.5e9        # bytes/s, 100 Gb/s
PER_NODE = 32        # processes (one core each) sharing a node's link
BETA = LINK / PER_NODE
T_CELL = 2.5e-9      # s per grid cell per step (24 bytes per cell at ~10 GB/s)
# ---- the bench disc ---------------------------------------------------------------
R_IN, R_OUT, FLARE = 0.03, 0.30, 0.05
VOLUME = 2 * math.pi * 2 * FLARE * (R_OUT**3 - R_IN**3) / 3
# Mean thickness 2 FLARE r over the particles (number density in r ~ r^2).
THICK = 2 * FLARE * 0.75 * (R_OUT**4 - R_IN**4) / (R_OUT**3 - R_IN**3)
BOX = (2 * R_OUT, 2 * R_OUT, 2 * FLARE * R_OUT)  # the grid's bounds


def halo(n_total, p, supports=1):
    """Halo particles of one domain: a shell `supports` kernel supports (2h
    each) deep around a cube of the domain's volume while it fits in the
    disc's thickness, else around a square column through the thickness (its
    lateral faces). Every face counts as shared."""
    s = (VOLUME / n_total) ** (1 / 3)  # mean spacing
    h = 1.2 * s
    d = supports * 2 * h
    v = VOLUME / p
    if v ** (1 / 3) <= THICK:
        side = v ** (1 / 3)
        shell = (side + 2 * d) ** 3 - side**3
    else:
        side = math.sqrt(v / THICK)
        shell = ((side + 2 * d) ** 2 - side**2) * THICK
    return shell / s**3, h


def cells(n_total, h):
    c = 1.0
    for length in BOX:
        c *= math.floor(length / (2 * h)) + 1
    return min(c, 4 * n_total + 1e5)


def efficiency(n_total, p, improved=False):
    """As built; or `improved`: messages to the adjacent domains only (26 in
    3-D) and grids laid out over each domain alone."""
    t1 = T1_SMALL if n_total < 1e6 else T1_LARGE
    tx = TX_SMALL if n_total < 1e6 else TX_LARGE
    n = n_total / p
    h_count, h = halo(n_total, p)
    h_count *= HALO_EXCESS
    peers = min(p - 1, 26) if improved else p - 1
    comm = 3 * 2 * math.log2(p) * ALPHA + 5 * peers * ALPHA + (
        h_count * (HALO_BYTES + REFRESH) + MIGRATED * n * BYTES) / BETA
    grid = 0.0 if improved else T_CELL * cells(n_total, h)
    tp = (1 + IMBALANCE) * (t1 * n + tx * (n + h_count)) + grid + comm
    return t1 * n_total / (p * tp), h_count / n, comm / tp, grid / tp


if __name__ == "__main__":
    print(f"alpha = {ALPHA * 1e6} us, beta = {BETA / 1e9:.2f} GB/s per process ({PER_NODE} per node), "
          f"imbalance {IMBALANCE:.0%}")
    print("N      P     halo/n   comm share  grid share  E (as built)  E (improved)")
    for n_total in (1e6, 1e7, 1e8):
        for p in (16, 64, 256, 1024):
            e, hf, cs, gs = efficiency(n_total, p)
            e2 = efficiency(n_total, p, improved=True)[0]
            print(f"{n_total:.0e}  {p:5d}  {hf:7.3f}  {cs:10.3f}  {gs:10.3f}  {e:12.2f}  {e2:12.2f}")
