#pragma once
// A scene: everything a run needs, parsed once from TOML into typed, validated
// values (the physics never sees a string). Every key: scene_keys.hpp, docs/scenes.md.
#include <array>
#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "sphdisc/kernel.hpp"

namespace sphdisc {

// External field the gas moves in.
enum class Frame {
  kNone,        // no gravity, inertial (shock tubes, shear boxes)
  kPointMass,   // a single point mass M1 = 1 at the origin, inertial (viscous ring)
  kBinary,      // the paper's co-rotating Roche frame (Eq. 2, docs/conventions.md)
};

// How particles are laid down at t = 0; "none" means they come only from the
// L1 injectors (the paper's runs).
enum class InitialSetup { kNone, kSod, kShearWave, kRing, kLattice };

enum class ViscosityLaw { kShakuraSunyaev, kConstant };
// How the physical-viscosity terms are integrated: inside the hydro step, which
// the viscous limit C_v h^2 / nu then bounds, or split off and super-time-stepped
// (RKL2, Meyer, Balsara & Aslam 2014; docs/physics.md).
enum class ViscousIntegrator { kExplicit, kRKL2 };

// Where the L1 injectors sit (docs/physics.md, Boundaries): the paper's few
// injectors on a cap distance_h x h inside L1 (stream width and mass flux
// scale with h), or a nozzle of fixed size in d12 filled on a lattice of
// spacing ~h (width and mass flux independent of h).
enum class InjectorLayout { kPaper, kNozzle };

// [time] dissipation_rate: the per-particle dissipation rate (snapshot
// DissipationRate) when the scene's observation asks for it, always, or never.
enum class DissipationOutput { kAuto, kOn, kOff };

// Every scene key's member is set to the key's default by the constructor and
// by the parser from the one key table (scene_keys.hpp); the defaults, ranges
// and units are there and in docs/scenes.md, not here.
struct Scene {
  Scene();
  std::string source;  // file name, for messages and /Parameters

  // [binary]
  double m1_msun, m2_msun;
  double separation_cm;
  double q() const { return m2_msun / m1_msun; }

  // [gas]
  double gamma;
  double mean_molecular_weight;
  double initial_temperature_K;  // for constructed initial conditions

  // [injection]
  bool injection;
  double injection_velocity_kms;
  double injection_temperature_K;
  InjectorLayout injector_layout;
  int injector_count;           // paper layout
  double injector_aperture_deg;
  double injector_distance_h;  // paper layout: from L1 towards the primary, units of h
  // Nozzle layout: the cap's radius across the stream (d12) and the density of
  // the injected gas (rho0). The default radius is sqrt(7/pi) x 0.005: the
  // cross-section 7 h^2 that the paper's 7 injectors feed at h = 0.005.
  double nozzle_radius;
  double injection_density;
  // The nozzle's cap lies on the sphere about L1 whose intersection with the
  // injection cone has exactly this radius.
  double nozzle_distance() const;
  // Distance of the injectors' cap from L1 (d12), for either layout.
  double injector_distance() const;

  // [sph]
  KernelKind kernel;
  double h;
  double alpha, beta;
  double xi;  // in units of h^2 (Eq. 13)
  int dimensions;
  double particle_mass;  // 0: h^d (so rho ~ rho0 near the injectors)
  std::size_t max_particles;  // a run beyond this stops (runaway injection)
  // smoothing = "fixed" (the paper: h everywhere) or "adaptive": h_i from the
  // target neighbour number with the grad-h terms; h stays the reference
  // length (particle mass, injectors, accretion radius, bounds below).
  bool adaptive_h;
  double target_neighbours;  // inside 2h; default eta = 1.2 for the dimension
  double h_min_h, h_max_h;  // bounds on h_i, units of h
  double h_tolerance;
  double list_skin;  // units of h: the kept pair lists' skin (global steps)

  // [viscosity] (physical, Eqs. 15-22)
  bool physical_viscosity;
  ViscosityLaw viscosity_law;
  double alpha_ss;
  double nu;      // constant law, code units
  double zeta_v;  // bulk viscosity coefficient (code units)
  ViscousIntegrator viscous_integrator;

  // [boundaries]
  double accretion_radius_h;
  double outer_radius;
  bool periodic[3];
  double box_min[3], box_max[3];

  // [time]
  double end_time;
  std::vector<double> snapshot_times;  // explicit times, sorted
  double snapshot_interval;  // or every this much (0: only at end)
  DissipationOutput dissipation_output;
  // Whether the force passes sum the dissipation rate and snapshots hold it:
  // resolved at load from dissipation_output and the scene's [observe] and
  // [fit] (a dissipation-weighted emissivity needs it).
  bool dissipation_rate = false;
  double diagnostics_interval;
  double courant;
  double force_factor;
  double energy_factor;
  double viscous_factor;
  double max_dt;
  int reorder_every;  // steps between space-filling reorders of the arrays
  // Global steps (every particle on the smallest step) or individual
  // power-of-two block steps (docs/physics.md).
  bool block_steps;
  // Block steps only: the time-step limiter of Saitoh & Makino (2009) with the
  // wake-up of Durier & Dalla Vecchia (2012) (docs/physics.md). Off only to
  // show what it prevents.
  bool step_limiter;
  // Block steps under mpirun: each process holds its own domain's particles
  // and imports the others it reads at each substep (docs/performance.md,
  // "Processes"), instead of holding every particle. Fixed h only.
  bool block_domains;
  double min_dt;               // a time-step below this stops the run (collapse)
  double checkpoint_wall_s;    // restart checkpoint every this many wall seconds (0: off)
  double checkpoint_interval;  // and every this much simulated time (0: off)

  // [physics]
  Frame frame;
  bool artificial_viscosity;

  // [initial]
  InitialSetup setup;
  std::map<std::string, double> setup_params;  // setup-specific numbers

  // Sections owned by other consumers ([observe], [fit]), with the overrides applied,
  // re-serialised as TOML text for them to parse and validate.
  std::string foreign_toml;

  // The scene's record, section.key -> text (the keys that apply, as the
  // table formats them), for /Parameters and logs.
  std::map<std::string, std::string> flat;

  double accretion_radius() const { return accretion_radius_h * h; }
  // All output times in (0, end_time], sorted, end_time last.
  std::vector<double> output_times() const;
};

// Parses and validates a scene file. `overrides` are "section.key=value" strings
// (TOML values), validated exactly like the file. Throws InputError naming the
// file and the key on any unknown key, wrong type or out-of-range value.
Scene load_scene(const std::string& path, const std::vector<std::string>& overrides = {});
Scene parse_scene(const std::string& toml_text, const std::string& source,
                  const std::vector<std::string>& overrides = {});

}  // namespace sphdisc
