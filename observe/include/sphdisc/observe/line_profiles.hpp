#pragma once
// Optically thin emission-line profiles from a snapshot (paper Sect. 4.2,
// Fig. 7): each particle adds a Gaussian centred on its radial velocity, of
// thermal width sqrt(k T / m_emitter), broadened by turbulence and by the
// instrument, weighted by an emissivity law.
#include <limits>
#include <string>
#include <vector>

#include "sphdisc/observe/snapshot.hpp"
#include "sphdisc/observe/tomography.hpp"

namespace sphdisc::observe {

// Where the observer sits (docs/conventions.md "Observer"): the unit vector towards the
// observer in the co-rotating frame is
//   n(phase) = (sin i cos 2 pi phase, -sin i sin 2 pi phase, cos i),
// and a particle of inertial velocity v_in (about the centre of mass) is seen at
//   v_r = gamma - v_in . n      (positive receding).
struct Observer {
  double inclination_deg = 90.0;  // the paper's lines of sight lie in the orbital plane
  double gamma_kms = 0.0;

  double sin_i() const;
  double cos_i() const;
};

// The paper's three phases (Fig. 7): superior conjunction (disc in front of the
// secondary) and the two quadratures.
inline constexpr double kPhaseSuperiorConjunction = 0.5;
inline constexpr double kPhaseFirstQuadrature = 0.25;
inline constexpr double kPhaseSecondQuadrature = 0.75;
// Names "superior-conjunction", "first-quadrature", "second-quadrature" and
// "paper" (all three, in the paper's order 0.5, 0.25, 0.75); throws InputError.
std::vector<double> phase_preset(const std::string& name);

// Emissivity law, per particle i (documented in docs/observe.md):
//   w_i = m_i (rho_i / rho_ref)^density_exponent (T_i / T_ref)^temperature_exponent
//             R_i^radius_exponent Q_i^dissipation_exponent
// for T_min <= T_i <= T_max, else 0; weights are then normalised to sum 1, so
// profiles are fractions of the line flux per km/s. R_i is the cylindrical radius
// about the primary (d12): the radial power law of tomography's disc models
// (Horne & Marsh 1986 take R^-1.5). Q_i is the particle's dissipation rate per unit
// mass (DissipationRate: artificial plus physical viscous heating), so that
// exponent 1 weights emission by the heat dissipated, m_i Q_i, as Foulkes et al.
// (2004) built their synthetic trailed spectra; a particle with Q_i <= 0 then
// does not emit. The default (all exponents 0, no window) is emission per unit
// mass; a zero exponent costs nothing. A density exponent needs the snapshot's
// Density dataset, a dissipation exponent its DissipationRate.
struct EmissionModel {
  double emitter_mass_amu = 1.00794;  // hydrogen; the thermal width scales as m^-1/2
  double turbulence_kms = 0.0;        // added in quadrature to the thermal width
  double instrumental_fwhm_kms = 0.0; // Gaussian instrument profile, profiles only
  double density_exponent = 0.0;
  double temperature_exponent = 0.0;
  double radius_exponent = 0.0;
  double dissipation_exponent = 0.0;
  double density_ref = 1.0;           // code units (rho0)
  double temperature_ref_K = 1e4;
  double temperature_min_K = 0.0;
  double temperature_max_K = std::numeric_limits<double>::infinity();
};
// Emitter masses by name: H, He, C, N, O, Ca, Fe (amu); throws InputError.
double emitter_mass_amu(const std::string& element);

// A snapshot turned into emitters: inertial velocities about the centre of mass
// in km/s (not yet projected), weights summing to 1 and intrinsic widths.
struct Emitters {
  std::vector<double> vx, vy, vz;  // km/s
  std::vector<double> weight;      // sum 1
  std::vector<double> sigma_kms;   // thermal (+) turbulent
  double q = 1, v0_kms = 0;        // binary and velocity unit, for K1, K2
  std::size_t size() const { return vx.size(); }
};
// Throws InputError when the law leaves no emission (e.g. an empty window) or
// needs Density or DissipationRate that the snapshot lacks.
Emitters make_emitters(const Snapshot& snap, const EmissionModel& model);

// Radial velocity semi-amplitudes of the stars, K = (x_cm or 1 - x_cm) v0 sin i.
double k1_kms(double q, double v0_kms, double inclination_deg);
double k2_kms(double q, double v0_kms, double inclination_deg);

// Line profiles at any phases on a velocity axis (flux per km/s, area = fraction
// of the emission on the axis). Each Gaussian is integrated exactly over each bin
// (differences of erf at the bin edges) and only bins within n_sigma of its
// centre are touched, so the cost per particle does not grow with the number of
// bins. OpenMP over particles.
TrailedSpectra line_profiles(const Emitters& em, const Observer& obs,
                             const std::vector<double>& phases, const VelocityAxis& axis,
                             double instrumental_fwhm_kms = 0.0, double n_sigma = 6.0);

// The model Doppler map (paper Fig. 8): each emitter binned at (Vx, Vy) =
// (v_x, v_y) sin i as a 2-D Gaussian of its intrinsic width, integrated exactly
// over pixels; flux per (km/s)^2.
DopplerMap model_doppler_map(const Emitters& em, const Observer& obs, const MapGrid& grid,
                             double n_sigma = 6.0);

// The |v_r| reach of the emitters at any phase (|v_xy| sin i + |v_z| cos i + 4 sigma
// + |gamma|): its largest value for quantile = 1, else that quantile over the
// emitting particles (so that a handful of particles near the accretion radius
// does not set a default axis several times wider than the disc).
double max_radial_speed_kms(const Emitters& em, const Observer& obs, double instrumental_fwhm_kms,
                            double quantile = 1.0);

}  // namespace sphdisc::observe
