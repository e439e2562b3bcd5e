#!/usr/bin/python3
"""docs/paper.md's table "Paper against sphdisc, every rung", from the committed
result directories (data/results/RUNG/{inviscid,viscous}/structure/summary.csv).

Usage: scripts/paper_table.py [RESULTS_DIR] [RUNG ...]
Prints the Markdown table, one column per rung (default: every rung found, in
the order paper005, nozzle010, nozzle005, nozzle0025, then the others).
Ratios are viscous / inviscid, except the particle number (inviscid / viscous,
as the paper states it).

Two rows are computed here from the committed per-bin and per-particle files,
with sphdisc structure's definitions (docs/structure.md), so that every rung has
them whichever sphdisc wrote its summary:
  - the artificial viscosity's continuum estimate, (1/20)(2 alpha/gamma) h/H +
    (3/(35 pi))(2 beta/gamma)(h/H)^2, from transport.csv (h/H = h / (r_c H/r) of
    each bin, the runs' fixed h), bulk mean weighted by the bins' mass; beta is
    the summary's av_beta, or the paper scenes' 2 where an older summary lacks it;
  - the pitch angle of the supersonic radial flux's m = 2 pattern, from
    particles.csv: the noise-weighted line of the arms' azimuth phi_2 against
    ln r over the bulk bins with A_2 > 4 / sqrt(N_eff), tan i = 1 / |d phi_2 / d ln r|.
Where the summary has them (pitch_angle_supersonic_deg, alpha_av_beta) they
must agree (the pitch angle to a fiftieth of its error, the CSV's rounding of
M_r), or the script stops.
"""
import csv
import math
import os
import sys

ORDER = ["paper005", "nozzle010", "nozzle005", "nozzle0025"]


def summary(path):
    out = {}
    with open(path) as f:
        rows = [r for r in f if not r.startswith("#")]
    for r in csv.DictReader(rows):
        try:
            out[r["key"]] = float(r["value"])
        except ValueError:
            out[r["key"]] = math.nan
    return out


def supersonic_arms(path, m):
    """Bulk means of the m = 1, 2, 3 Fourier amplitudes of the supersonic disc
    particles (|M_r| > 1), in the bins of sphdisc structure (0.01 from r = 0,
    wholly inside the bulk), weighted by the bin's supersonic mass; and of the
    noise of random azimuths, sqrt(pi) / sqrt(N) per bin (the mean of 2 |sum
    exp(-i m phi)| / N)."""
    with open(path) as f:
        rows = [r for r in f if not r.startswith("#")]
    lo, hi, dr = m["bulk_r_lo"], m["bulk_r_hi"], 0.01
    bins = {}
    for r in csv.DictReader(rows):
        if r["class"] != "disc" or abs(float(r["M_r"])) <= 1:
            continue
        rx = float(r["r_xy"])
        k = int(rx / dr)
        if k * dr < lo - 1e-12 or (k + 1) * dr > hi + 1e-12:
            continue
        bins.setdefault(k, []).append((math.radians(float(r["phi_deg"])), float(r["mass"])))
    amp = {1: 0.0, 2: 0.0, 3: 0.0}
    noise = wsum = 0.0
    for ps in bins.values():
        w = sum(q for _, q in ps)
        for mm in amp:
            c = sum(q * complex(math.cos(mm * ph), -math.sin(mm * ph)) for ph, q in ps)
            amp[mm] += w * 2 * abs(c) / w
        noise += w * math.sqrt(math.pi / len(ps))
        wsum += w
    return {k: v / wsum for k, v in amp.items()}, noise / wsum


def rows_of(path):
    with open(path) as f:
        return list(csv.DictReader(r for r in f if not r.startswith("#")))


def in_bulk(lo_edge, hi_edge, m):
    return lo_edge >= m["bulk_r_lo"] - 1e-12 and hi_edge <= m["bulk_r_hi"] + 1e-12


def av_estimate(path, m):
    """Bulk means of the AV estimate's linear and beta terms (docs/structure.md)."""
    alpha, gamma, h = m["av_alpha"], m["gamma"], m["smoothing_h"]
    beta = m.get("av_beta", 2.0 if alpha > 0 else 0.0)
    lin = quad = w = 0.0
    for b in rows_of(path):
        lo, hi = float(b["r_lo"]), float(b["r_hi"])
        if int(b["count"]) == 0 or not in_bulk(lo, hi, m):
            continue
        mass = float(b["surface_density"]) * math.pi * (hi * hi - lo * lo)
        x = h / (float(b["aspect_ratio"]) * float(b["r_c"]))
        lin += mass * 0.05 * (2 * alpha / gamma) * x
        quad += mass * 3 / (35 * math.pi) * (2 * beta / gamma) * x * x
        w += mass
    lin, quad = lin / w, quad / w
    if "alpha_av_beta" in m and not (math.isclose(lin, m["alpha_av_linear"], rel_tol=1e-6, abs_tol=1e-9) and
                                     math.isclose(quad, m["alpha_av_beta"], rel_tol=1e-6, abs_tol=1e-9)):
        sys.exit(f"{path}: AV estimate {lin:.6g} + {quad:.6g} here against the summary's "
                 f"{m['alpha_av_linear']:.6g} + {m['alpha_av_beta']:.6g}")
    return lin, quad


def density_m2(path, m):
    """The surface density's m = 2 amplitude against particle noise in the bulk bins:
    how many exceed 4 / sqrt(N), and the median of A_2 sqrt(N) (2 sqrt(ln 2) = 1.67
    for N random azimuths: the Rayleigh distribution of 2 |sum e^{-2 i phi}| / sqrt(N))."""
    n_bins = n_sig = 0
    z = []
    for b in rows_of(path):
        n = int(b["count"])
        if n == 0 or not in_bulk(float(b["r_lo"]), float(b["r_hi"]), m):
            continue
        a2 = float(b["fourier_a2"])
        n_bins += 1
        n_sig += a2 > 4 / math.sqrt(n)
        z.append(a2 * math.sqrt(n))
    z.sort()
    med = (z[(len(z) - 1) // 2] + z[len(z) // 2]) / 2 if z else math.nan
    return n_sig, n_bins, med


def supersonic_pitch(path, m):
    """Pitch angle (deg), its error (deg), slope d phi_2 / d ln r (deg) and bins of
    the supersonic disc particles' m = 2 pattern, as sphdisc structure fits it."""
    bins = {}
    for r in rows_of(path):
        if r["class"] != "disc" or abs(float(r["M_r"])) <= 1:
            continue
        k = int(float(r["r_xy"]) / 0.01)
        if in_bulk(k * 0.01, (k + 1) * 0.01, m):
            bins.setdefault(k, []).append((math.radians(float(r["phi_deg"])), float(r["mass"])))
    pts = []
    for k in sorted(bins):
        ps = bins[k]
        w, w2 = sum(q for _, q in ps), sum(q * q for _, q in ps)
        c = sum(q * complex(math.cos(2 * ph), -math.sin(2 * ph)) for ph, q in ps)
        a2, neff = 2 * abs(c) / w, w * w / w2
        if not a2 > 4 / math.sqrt(neff):
            continue
        ph = math.degrees(-math.atan2(c.imag, c.real) / 2) % 180
        if pts:
            ph += 180 * round((pts[-1][1] - ph) / 180)
        pts.append((math.log((k + 0.5) * 0.01), ph, math.degrees(1) ** 2 / (2 * neff * a2 * a2)))
    if len(pts) < 3:
        return math.nan, math.nan, math.nan, len(pts)
    sw = sum(1 / v for _, _, v in pts)
    mx = sum(x / v for x, _, v in pts) / sw
    my = sum(y / v for _, y, v in pts) / sw
    sxx = sum((x - mx) ** 2 / v for x, _, v in pts)
    slope = sum((x - mx) * (y - my) / v for x, y, v in pts) / sxx
    chi2 = sum((y - my - slope * (x - mx)) ** 2 / v for x, y, v in pts)
    err = max(1.0, math.sqrt(chi2 / (len(pts) - 2))) / math.sqrt(sxx)
    s_rad = math.radians(slope)
    pitch, perr = math.degrees(math.atan(1 / abs(s_rad))), err / (1 + s_rad * s_rad)
    # particles.csv rounds M_r to 6 digits: a particle within 5e-6 of |M_r| = 1 can fall on
    # the other side here, moving one bin's phase by ~1 / (N A_2) rad; a fiftieth of the
    # error bounds that.
    key = "pitch_angle_supersonic_deg"
    if key in m and not (math.isclose(pitch, m[key], abs_tol=0.02 * perr + 1e-6) or
                         (math.isnan(m[key]) and math.isnan(pitch))):
        sys.exit(f"{path}: supersonic pitch angle {pitch:.6g} deg here against the summary's {m[key]:.6g}")
    return pitch, perr, slope, len(pts)


def load(results, rung):
    s = {}
    for m in ("inviscid", "viscous"):
        p = os.path.join(results, rung, m, "structure", "summary.csv")
        if not os.path.isfile(p):
            sys.exit(f"{p}: missing (expected sphdisc structure's summary.csv of the {m} model)")
        s[m] = summary(p)
        d = os.path.join(results, rung, m, "structure")
        s[m]["arms"] = supersonic_arms(os.path.join(d, "particles.csv"), s[m])
        s[m]["pitch_s"] = supersonic_pitch(os.path.join(d, "particles.csv"), s[m])
        s[m]["av"] = av_estimate(os.path.join(d, "transport.csv"), s[m])
        s[m]["m2"] = density_m2(os.path.join(d, "transport.csv"), s[m])
    return s


def arms(m):
    a, noise = m["arms"]
    best = max(a, key=a.get)
    return f"{a[1]:.2f}, {a[2]:.2f}, {a[3]:.2f} (noise {noise:.2f}): m = {best}"


def g(x, d=3):
    return f"{x:.{d}g}" if math.isfinite(x) else "nan"


def ratio(a, b, fmt="{:.4g}"):
    return f"{fmt.format(a)} / {fmt.format(b)} = {a / b:.2f}"


def pair(s, key, fmt="{:.3f}"):
    return f"{fmt.format(s['inviscid'][key])} / {fmt.format(s['viscous'][key])}"


def shells(m):
    v = [m[f"mach_t_shell_{k}"] for k in range(6)]
    return f"{v[5]:.1f} to {max(v):.1f}"


def pitch_s(m):
    p, e, slope, n = m["pitch_s"]
    if n < 3 or not math.isfinite(p):
        return f"none ({n} bins)"
    return f"{p:.1f} +- {e:.1f} deg ({'trailing' if slope < 0 else 'leading'}, {n} bins)"


def m2(s):
    return " / ".join("{} of {}, {:.2f}".format(*s[k]["m2"]) for k in ("inviscid", "viscous"))


def av(m):
    lin, quad = m["av"]
    return f"{m['alpha_steady']:.3f} / {lin + quad:.3f} ({lin:.3f} + {quad:.3f})"


def pitch(m):
    if m["pitch_bins"] < 3 or not math.isfinite(m["pitch_angle_deg"]):
        return "none"
    sense = "trailing" if m["phase2_slope_deg"] < 0 else "leading"
    return f"{m['pitch_angle_deg']:.0f} deg ({sense}, {m['pitch_bins']:.0f} bins)"


ROWS = [
    ("time of the snapshot", "22", lambda s: pair(s, "time", "{:.4g}")),
    ("disc radius ratio (mass-weighted mean r_xy)", "~1.5 (\"up to 50%\")",
     lambda s: ratio(s["viscous"]["r_mean"], s["inviscid"]["r_mean"])),
    ("full latitudinal spread 2 theta_90, inviscid / viscous", "~25 / ~15 deg",
     lambda s: pair(s, "opening_angle_deg", "{:.1f}") + " deg"),
    ("accretion-rate ratio (mean over the last orbit)", "~2",
     lambda s: ratio(s["viscous"]["accretion_rate_mean"], s["inviscid"]["accretion_rate_mean"], "{:.1f}")),
    ("particle-number ratio (all; disc)", "~2",
     lambda s: ratio(s["inviscid"]["n_total"], s["viscous"]["n_total"], "{:.0f}") + "; " +
     ratio(s["inviscid"]["n_disc"], s["viscous"]["n_disc"], "{:.0f}")),
    ("M_t, edge (0.25-0.30) to bulk (largest shell mean), inviscid", "9 to 15", lambda s: shells(s["inviscid"])),
    ("M_t, edge to bulk, viscous", "8 to 11", lambda s: shells(s["viscous"])),
    ("slope of log J vs log r, inviscid / viscous", "~1/2",
     lambda s: pair(s, "j_slope") + f" (+-{max(s['inviscid']['j_slope_stderr'], s['viscous']['j_slope_stderr']):.3f})"),
    ("mean radius / Eq. 23 as printed", "1", lambda s: pair(s, "r_mean_over_eq23_printed", "{:.2f}")),
    ("mean radius / the cubic through the paper's points + 0.1 alpha_ss", "1",
     lambda s: pair(s, "r_mean_over_cubic_alpha", "{:.2f}")),
    ("m = 2 amplitude of Sigma, bulk mean, inviscid / viscous", "two spirals", lambda s: pair(s, "fourier_a2")),
    ("Sigma's m = 2 against noise: bulk bins with A_2 > 4 / sqrt(N); median A_2 sqrt(N) (random: 1.67)", "",
     m2),
    ("m = 2 amplitude of the supersonic radial flux alone, bulk mean", "two spirals in it",
     lambda s: pair(s, "fourier_a2_supersonic", "{:.2f}")),
    ("supersonic radial flux: bulk A_1, A_2, A_3, inviscid", "two arms", lambda s: arms(s["inviscid"])),
    ("the same, viscous", "two arms", lambda s: arms(s["viscous"])),
    ("m = 2 pitch angle of Sigma, inviscid / viscous", "more open when viscous",
     lambda s: pitch(s["inviscid"]) + " / " + pitch(s["viscous"])),
    ("m = 2 pitch angle of the supersonic radial flux, inviscid", "more open when viscous",
     lambda s: pitch_s(s["inviscid"])),
    ("the same, viscous", "", lambda s: pitch_s(s["viscous"])),
    ("alpha_steady / AV estimate (linear + beta term) at this snapshot, inviscid", "", lambda s: av(s["inviscid"])),
    ("the same, viscous", "", lambda s: av(s["viscous"])),
    ("H / r, bulk mean, inviscid / viscous", "", lambda s: pair(s, "aspect_ratio")),
    ("mean disc temperature, inviscid / viscous", "",
     lambda s: f"{s['inviscid']['temperature_mean_K'] / 1e5:.1f} / {s['viscous']['temperature_mean_K'] / 1e5:.1f} x 1e5 K"),
]


def main():
    args = sys.argv[1:]
    results = args.pop(0) if args else os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "data",
                                                    "results")
    if not os.path.isdir(results):
        sys.exit(f"{results}: not a directory (expected data/results with RUNG/MODEL/structure/summary.csv)")
    rungs = args or sorted((r for r in os.listdir(results) if os.path.isdir(os.path.join(results, r))),
                           key=lambda r: (ORDER.index(r) if r in ORDER else len(ORDER), r))
    data = [load(results, r) for r in rungs]
    print("| quantity | paper | " + " | ".join(rungs) + " |")
    print("|---" * (len(rungs) + 2) + "|")
    for name, paper, f in ROWS:
        print(f"| {name} | {paper} | " + " | ".join(f(s) for s in data) + " |")


if __name__ == "__main__":
    main()
