#pragma once
// Disc-structure measurements of a snapshot (paper Sect. 4,
// Figs. 3, 4, 5, 6, 9 and Eq. 23). Definitions are in docs/structure.md; in short:
//
//  * Velocities are taken about the primary in a non-rotating frame,
//    v' = v_rot + Omega x r (the origin is the primary), because the disc rotates
//    about the primary: Keplerian gas has v'_phi = sqrt(M1 / r_xy) whatever the
//    frame's rotation, and M_t = v'_phi / c_s is what the paper's "M_t ~ 9-15" means.
//    v_r is the same in both frames (Omega x r is azimuthal).
//  * Disc particles: bound to the primary (two-body specific energy
//    E = v'^2/2 - M1/|r| < 0), inside the primary's Roche lobe
//    (Binary::inside_primary_lobe), and on an orbit of osculating eccentricity
//    e < max_eccentricity. The last cut separates the stream: gas leaving L1 is
//    itself bound to the primary (q = 1: E ~ -0.84 at L1 with v_inj = 0.25), so
//    energy alone cannot tell it from the disc, but its orbit is very eccentric
//    (e ~ 0.73-0.76 on its first pass) while disc gas is near-circular (e ~ (c_s / v_K)^2). With
//    max_eccentricity = 1 the criterion is exactly "bound and inside the lobe".
//  * Not disc and inside the lobe with v_r <= 0: stream (gas falling in on an
//    eccentric or unbound orbit). Everything else is halo (outside the lobe, or
//    moving outwards on an unbound or eccentric orbit: the paper's outflowing halo).
//  * Radii are cylindrical, r_xy = sqrt(x^2 + y^2), from the primary.
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "sphdisc/observe/snapshot.hpp"

namespace sphdisc::observe {

enum class ParticleClass : int { kDisc = 0, kStream = 1, kHalo = 2 };
const char* to_string(ParticleClass c);

struct StructureOptions {
  double max_eccentricity = 0.5;  // disc: osculating e below this (1 = bound only)
  double alpha_ss = 0.0;          // for Eq. 23 only (the snapshot's own model)
  double enclosed_fraction = 0.9;  // R_f: r_xy enclosing this fraction of disc mass
  double spread_fraction = 0.9;    // theta_f: latitude containing this fraction of disc mass
  double profile_dr = 0.01;        // radial profile bin width (d12)
  double profile_rmax = 0.6;       // outer edge of the profiles (the paper's ejection sphere)
  double fit_rmin = 0.0;           // log J / log T fits use disc particles with
  double fit_rmax = std::numeric_limits<double>::infinity();  // fit_rmin <= r_xy <= fit_rmax
  int azimuth_bins = 36;           // Fig. 9: bins in azimuth per shell
  double shell_dr = 0.05;          // Fig. 9: shell thickness
  int shells = 6;                  // Fig. 9: 0-0.05, ..., 0.25-0.30
  // Transport and spiral arms (measure_transport). NaN: from the snapshot's
  // /Parameters (sph.alpha with physics.artificial_viscosity, sph.h,
  // boundaries.accretion_radius_h x sph.h), else 0.
  double av_alpha = std::numeric_limits<double>::quiet_NaN();  // the paper's alpha of Eq. 12
  double av_beta = std::numeric_limits<double>::quiet_NaN();   // and its beta (sph.beta)
  double smoothing_h = std::numeric_limits<double>::quiet_NaN();
  double accretion_radius = std::numeric_limits<double>::quiet_NaN();
};

// Per-particle quantities about the primary (all particles, code units).
struct ParticleMeasures {
  std::vector<ParticleClass> cls;
  std::vector<unsigned char> inside_lobe;
  std::vector<double> r_xy;          // cylindrical radius
  std::vector<double> phi;           // azimuth atan2(y, x) in [0, 2 pi), from the x axis (towards the secondary)
  std::vector<double> latitude;      // atan(|z| / r_xy), radians, >= 0 (Fig. 4)
  std::vector<double> v_r, v_phi;    // cylindrical components of v' (inertial, about the primary)
  std::vector<double> sound_speed;   // c_s = sqrt(gamma (gamma - 1) u)
  std::vector<double> mach_r, mach_t;  // M_r = v_r / c_s, M_t = v_phi / c_s
  std::vector<double> j;             // specific angular momentum about the z axis, r_xy v'_phi
  std::vector<double> energy;        // two-body specific energy v'^2/2 - M1/|r|
  std::vector<double> eccentricity;  // osculating two-body eccentricity (>= 1: unbound)
  std::vector<double> temperature_K;
};
ParticleMeasures measure_particles(const Snapshot& s, const StructureOptions& o = {});

// Eq. 23 as printed: 0.1 alpha_ss + 0.0062 q^3 - 0.0227 q^2 - 0.0769 q + 0.2933.
double eq23_printed(double q, double alpha_ss);
// docs/conventions.md: the cubic through the paper's four inviscid points (q, R) = (0.5, 0.25),
// (1, 0.20), (2.5, 0.15), (5, 0.12): -0.00622 q^3 + 0.05822 q^2 - 0.17644 q + 0.32444.
double eq23_cubic(double q);

// Mass-weighted quantile: the smallest value v with (mass of values <= v) >= f M.
double weighted_quantile(std::vector<std::pair<double, double>> value_mass, double f);

// Least-squares line log10 y = intercept + slope log10 x (every point weighs the same).
struct PowerLawFit {
  std::size_t n = 0;
  double slope = std::numeric_limits<double>::quiet_NaN();
  double slope_stderr = std::numeric_limits<double>::quiet_NaN();
  double intercept = std::numeric_limits<double>::quiet_NaN();
};
PowerLawFit fit_power_law(const std::vector<double>& x, const std::vector<double>& y);

struct MachSelection {
  std::string name;   // "supersonic", "0.00-0.25", ...
  double lo, hi;      // |M_r| range: lo <= |M_r| < hi ("supersonic": |M_r| > 1; the last band includes 1)
  std::size_t count_all = 0, count_disc = 0;
};
// Fig. 2 (|M_r| > 1) and the four subsonic bands of Fig. 3. Returns the index into
// the list of selections for |M_r| = m.
std::vector<MachSelection> radial_mach_selections();
std::size_t radial_mach_selection_index(double abs_mach_r);

struct ProfileBin {
  double r_lo = 0, r_hi = 0;
  std::size_t count = 0;
  double mass = 0;
  double surface_density = 0;  // mass / (pi (r_hi^2 - r_lo^2)), code units
  double r_mean = 0;           // mass-weighted means of disc particles in the bin
  double j_mean = 0, j_std = 0;
  double temperature_mean = 0, temperature_std = 0, temperature_min = 0, temperature_max = 0;
  double mach_t_mean = 0;
};

struct AzimuthBin {
  int shell = 0;
  double r_lo = 0, r_hi = 0;
  double phi_lo_deg = 0, phi_hi_deg = 0;
  std::size_t count = 0;
  double mach_t_mean = 0, mach_t_std = 0, mach_t_min = 0, mach_t_max = 0;
};
struct ShellSummary {
  double r_lo = 0, r_hi = 0;
  std::size_t count = 0;
  double mach_t_mean = 0, mach_t_min = 0, mach_t_max = 0;
};

// Angular-momentum transport and the m = 1, 2 Fourier amplitudes of the disc
// surface density, in the bins of the radial profile (docs/structure.md,
// "Effective alpha" and "Spiral arms"). Code units.
struct TransportBin {
  double r_lo = 0, r_hi = 0, r_c = 0;  // r_c: the bin's centre
  std::size_t count = 0;
  double surface_density = 0;   // disc mass / annulus area
  double mass_flux = 0;         // Mdot(r) = -(1/dr) sum m v_r, inwards positive
  double nu_sigma = 0;          // nu Sigma from the torque balance (zero torque at r = 0)
  double nu_eff = 0;            // nu_sigma / Sigma
  double sound_speed2 = 0;      // mass-weighted <c_s^2>
  double aspect_ratio = 0;      // H / r = sqrt(<c_s^2>) / v_K (the paper's H, Sect. 3)
  double alpha_eff = 0;         // nu_eff Omega_K / <c_s^2>
  double alpha_steady = 0;      // from the mean accretion rate, steady disc (NaN without diagnostics)
  double alpha_reynolds = 0;    // <dv_r dv_phi> / <c_s^2>
  // Continuum estimate of the artificial viscosity's alpha_ss (0 when off) for the
  // one-sided (approaching pairs) form, with h the bin's mass-weighted mean smoothing
  // length (the scene's h where the snapshot has none) and H = sqrt(<c_s^2>) / Omega_K:
  // alpha_av_linear = (1/20)(2 alpha / gamma) h / H, alpha_av_beta = (3 / (35 pi))
  // (2 beta / gamma)(h / H)^2, alpha_av_estimate their sum (docs/structure.md).
  double alpha_av_estimate = 0, alpha_av_linear = 0, alpha_av_beta = 0;
  double fourier_a1 = 0, fourier_a2 = 0;  // 2 |sum m e^{-i m phi}| / sum m: delta Sigma / Sigma of a cos(m phi) wave
  double fourier_phase2_deg = 0;          // azimuth of an m = 2 maximum, [0, 180)
  // The same m = 2 amplitude and phase of the supersonic radial flux alone (|M_r| > 1,
  // Fig. 2), and its particle count: the paper's spirals show there.
  std::size_t count_supersonic = 0;
  double fourier_a2_supersonic = 0, fourier_phase2_supersonic_deg = 0;
};
// Pitch angle of an m = 2 pattern from its phase by radius (docs/structure.md, "Spiral arms").
struct PitchFit {
  std::size_t bins = 0;         // bulk bins with A2 > 4 / sqrt(N_eff) that enter the fit (NaN below 3)
  double phase2_slope_deg = 0;  // d phase2 / d ln r (deg); < 0: trailing in this counter-clockwise disc
  double pitch_angle_deg = 0;   // atan(1 / |d phase2 / d ln r|)
  double pitch_angle_err_deg = 0;  // from the phases' particle noise, scaled up by sqrt(chi^2 / dof) where > 1
};
struct TransportSummary {
  double bulk_r_lo = 0, bulk_r_hi = 0;  // the bins fully between the radii enclosing 10% and 90% of the disc mass
  std::size_t bulk_bins = 0;
  // Mass-weighted means over the bulk bins.
  double alpha_eff = 0, alpha_steady = 0, alpha_reynolds = 0, aspect_ratio = 0;
  double alpha_av_estimate = 0, alpha_av_linear = 0, alpha_av_beta = 0;
  double fourier_a2 = 0, fourier_a2_supersonic = 0;
  // Pitch angles of the m = 2 pattern of the surface density and of the supersonic
  // radial flux: weighted least-squares line of the unwrapped phase against ln r over
  // the bulk bins where A2 > 4 / sqrt(N_eff) (noise: ~1.8 / sqrt(N_eff)).
  PitchFit pitch, pitch_supersonic;
};

struct StructureResult {
  std::string source;
  double time = 0, q = 1, gamma = 1, alpha_ss = 0;
  double unit_mass_g = 0, unit_length_cm = 0;
  std::size_t n_total = 0, n_disc = 0, n_stream = 0, n_halo = 0;
  double mass_total = 0, mass_disc = 0, mass_stream = 0, mass_halo = 0;  // code units
  double disc_mass_g() const { return mass_disc * unit_mass_g; }

  // Disc radius (cylindrical, disc particles).
  double r_mean = 0;      // mass-weighted mean r_xy: the "mean disc radius"
  double r_median = 0;    // r_xy enclosing half the disc mass
  double r_enclosing = 0;  // r_xy enclosing enclosed_fraction of the disc mass
  double enclosed_fraction = 0.9;
  double r_eq23_printed = 0, r_eq23_cubic = 0, r_eq23_cubic_alpha = 0;

  // Latitudinal spread (Fig. 4), degrees.
  double spread_fraction = 0.9;
  double latitude_quantile_deg = 0;  // theta_f: |latitude| containing spread_fraction of disc mass
  double opening_angle_deg = 0;      // 2 theta_f: full wedge, the one to compare with 25 / 15 deg
  double latitude_rms_deg = 0;       // mass-weighted rms latitude
  double scale_height_ratio = 0;     // rms of z / r_xy (H/r of a Gaussian disc)

  // Mach numbers of disc particles (mass-weighted means).
  double mach_t_mean = 0, mach_r_rms = 0;
  std::vector<MachSelection> selections;

  std::vector<ProfileBin> profile;
  PowerLawFit j_fit, temperature_fit;
  double temperature_mean_K = 0;  // mass-weighted over the disc

  std::vector<ShellSummary> shells;
  std::vector<AzimuthBin> azimuth;

  std::vector<TransportBin> transport;
  TransportSummary transport_summary;
  double av_alpha = 0, av_beta = 0, smoothing_h = 0, accretion_radius = 0;  // as used by measure_transport
};

StructureResult measure_structure(const Snapshot& s, const ParticleMeasures& pm,
                                  const StructureOptions& o = {});

// Accretion rate over time from the diagnostics CSV the simulation writes beside
// its snapshots (Fig. 6). Columns are found by header name; extra columns are ignored.
struct AccretionHistory {
  std::string source;
  std::vector<double> time, accreted, accretion_rate, accretion_rate_g_s;
};
// Throws InputError "FILE: column NAME: missing" or "FILE: line N: column NAME: ...".
AccretionHistory read_diagnostics(const std::string& path);

struct AccretionSummary {
  bool present = false;
  std::string source;
  double time = 0;              // time of the row used (the last with time <= the snapshot's)
  double accreted = 0;          // particles accreted by then
  double rate = 0, rate_g_s = 0;  // accretion rate at that row (particles per unit time, g/s)
  double window = 0;            // averaging window (one orbital period, 2 pi, or less if shorter)
  double mean_rate = 0, mean_rate_g_s = 0;  // mean over the window ending at that row
};
AccretionSummary summarise_accretion(const AccretionHistory& h, double snapshot_time);

// Fills r.transport and r.transport_summary (structure_transport.cpp); called by
// measure_structure, and again with the accretion summary for alpha_steady.
//  * alpha_eff: angular-momentum conservation of a thin Keplerian disc, where
//    the flows are measured (Pringle 1981): -Mdot dj/dr = dG/dr with
//    G = -3 pi nu Sigma j and j = sqrt(M1 r), so that with zero torque at the
//    centre nu Sigma (r) = (1 / (3 pi j)) int_0^r Mdot j' dr'. It holds whether or
//    not the disc is steady (the d Sigma / dt terms cancel through the
//    continuity equation). alpha = nu Omega_K / c_s^2 (nu = alpha c_s H).
//  * alpha_steady: the steady disc fed at the accretion rate,
//    nu Sigma = Mdot (1 - sqrt(r_in / r)) / (3 pi), r_in the accretion radius.
//  * alpha_reynolds: the velocity fluctuations' stress, v_phi taken about the
//    local Keplerian speed.
//  * alpha_av_estimate: SPH artificial viscosity in the continuum limit of a
//    uniform Keplerian shear, acting on approaching pairs only (as sphdisc's does):
//    nu = (1/20) alpha_AV c_s h + (2 / (35 pi)) beta_AV h^2 |S|, |S| = 1.5 Omega_K
//    (half of Lodato & Price 2010's 1/10 for the two-sided linear term, plus the
//    beta term), where the paper's Eq. 14 (1 + eta) form is the standard form with
//    alpha_AV = 2 alpha / gamma, beta_AV = 2 beta / gamma (derivation:
//    docs/structure.md and docs/paper.md).
void measure_transport(const Snapshot& s, const ParticleMeasures& pm, const StructureOptions& o,
                       StructureResult& r, const AccretionSummary* accretion = nullptr);

// Reads a number from the snapshot's /Parameters group whose attribute name is
// `key` or ends with "." or "/" + key (case-insensitive), numeric or text.
// Returns false where there is none.
bool read_snapshot_parameter(const std::string& path, const std::string& key, double& value);
// The same attribute as text (numbers printed with %.17g).
bool read_snapshot_parameter_text(const std::string& path, const std::string& key, std::string& value);

// ---- Report (structure_report.cpp) ----

// Named scalars of one model, in report order: the rows of summary.txt and of
// the comparison table.
struct SummaryRow {
  std::string key;    // machine name (CSV)
  std::string label;  // human label
  double value;
};
std::vector<SummaryRow> summary_rows(const StructureResult& r, const AccretionSummary& a);

// Writes particles.csv, classes.csv, radial_mach_counts.csv,
// radial_mach_selections.csv, profile.csv, fits.csv, azimuthal_mach_t.csv,
// shells.csv, accretion.csv (when history is given) and summary.csv into dir
// (created if missing), each atomically. per_particle_files = false leaves out the
// two files with a row per particle (particles.csv, radial_mach_selections.csv:
// ~250 bytes a particle).
void write_structure_csvs(const std::string& dir, const Snapshot& s, const ParticleMeasures& pm,
                          const StructureResult& r, const AccretionHistory* history,
                          const AccretionSummary& a, bool per_particle_files = true);
std::string summary_text(const StructureResult& r, const AccretionSummary& a);
// Side-by-side table of two models (the paper's inviscid / viscous comparison).
std::string comparison_text(const StructureResult& a, const AccretionSummary& aa,
                            const StructureResult& b, const AccretionSummary& ab);
std::string comparison_csv(const StructureResult& a, const AccretionSummary& aa,
                           const StructureResult& b, const AccretionSummary& ab);

}  // namespace sphdisc::observe
