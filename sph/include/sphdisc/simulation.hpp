#pragma once
// A run: particles, the hydro composed for the scene, the external frame, the
// boundaries and a second-order kick-drift-kick leapfrog.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sphdisc/boundaries.hpp"
#include "sphdisc/hydro.hpp"
#include "sphdisc/neighbours.hpp"
#include "sphdisc/particles.hpp"
#include "sphdisc/roche.hpp"
#include "sphdisc/scene.hpp"
#include "sphdisc/units.hpp"

namespace sphdisc {

struct Energies {
  double kinetic = 0;    // sum m v^2 / 2 (frame velocities)
  double thermal = 0;    // sum m eps
  double potential = 0;  // sum m Phi (Phi_eff in the binary frame)
  double total() const { return kinetic + thermal + potential; }
};

// Every floor or cap that can change a particle's state, and the limiter's
// wake-ups, counted over the run (docs/robustness.md): a non-zero count means
// the floor shaped the result. X(member, diagnostics.csv column, snapshot
// Header attribute, what one count is).
#define SPHDISC_CLAMPS(X)                                                                            \
  X(energy_floor, "clamp_energy_floor", "ClampEnergyFloor",                                          \
    "particle-steps whose closing thermal energy was raised to the floor 1e-3 eps_half")             \
  X(omega_floor, "clamp_omega_floor", "ClampOmegaFloor",                                             \
    "adaptive-h density evaluations whose grad-h Omega was raised to the floor 0.1")                 \
  X(h_max, "clamp_h_max", "ClampHMax", "adaptive-h density evaluations held at [sph] h_max_h")      \
  X(h_min, "clamp_h_min", "ClampHMin", "adaptive-h density evaluations held at [sph] h_min_h")      \
  X(limiter_wakeups, "limiter_wakeups", "LimiterWakeups",                                            \
    "block steps: steps cut short by the time-step limiter (a neighbour's signal arrived)")

struct ClampCounts {
#define SPHDISC_DECLARE_CLAMP(name, column, attribute, what) std::uint64_t name = 0;
  SPHDISC_CLAMPS(SPHDISC_DECLARE_CLAMP)
#undef SPHDISC_DECLARE_CLAMP
};
// One line per non-zero count ("" when none bound), for the end of a run.
std::string describe_clamps(const ClampCounts& c);

struct DiagnosticsRow {
  double time;
  std::size_t particles, injected, accreted, ejected;
  double accretion_rate;      // particles per unit time over the last interval
  double accretion_rate_g_s;  // the same in g/s
  double total_mass;          // code units
  double kinetic, thermal, potential;
  double angular_momentum;    // z, about the primary, non-rotating velocities
  ClampCounts clamps;         // cumulative, since t = 0
};

// The diagnostics columns in order, f(column name, member): the one list that
// diagnostics.csv and the checkpoint's copy of the rows are written from.
template <class Row, class F>
void for_each_diagnostics_column(Row& r, F&& f) {
  f("time", r.time);
  f("particles", r.particles);
  f("injected", r.injected);
  f("accreted", r.accreted);
  f("ejected", r.ejected);
  f("accretion_rate", r.accretion_rate);
  f("accretion_rate_g_s", r.accretion_rate_g_s);
  f("total_mass", r.total_mass);
  f("kinetic_energy", r.kinetic);
  f("thermal_energy", r.thermal);
  f("potential_energy", r.potential);
  f("angular_momentum", r.angular_momentum);
#define SPHDISC_CLAMP_COLUMN(name, column, attribute, what) f(column, r.clamps.name);
  SPHDISC_CLAMPS(SPHDISC_CLAMP_COLUMN)
#undef SPHDISC_CLAMP_COLUMN
}

// Everything besides the particles and the scene that determines the next
// step: what a checkpoint must hold for a resumed run to be bitwise identical.
struct SimulationState {
  double time = 0;
  std::size_t steps = 0;  // also phases the cell reorder (every reorder_every steps)
  double dt_next = 0;
  BoundaryCounts counts;
  std::uint64_t next_id = 0;
  double particle_mass = 0;
  ClampCounts clamps;
};

// The stage count s of RKL2 for a step `ratio` times the explicit parabolic
// step: the least s >= 2 with (s^2 + s - 2) / 4 >= ratio (Meyer, Balsara &
// Aslam 2014).
int rkl2_stages(double ratio);

// Lays down the particles of the scene's [initial] setup (none: empty).
Particles make_initial_particles(const Scene& s, const Units& u);

class DomainDecomposition;
class ForceShare;
struct DecompositionCounts;

// Whether a Simulation is one run spread over all processes of an MPI launch
// (domain_decomposition.hpp; `sphdisc simulate` under mpirun) or a run of this
// process alone (everything else, also under mpirun: ensembles of runs).
enum class Spread { kThisProcess, kAllProcesses };

// A fresh stamp for a set of marks (one per grid cell): stamps only grow, so
// no mark holds it yet, and the marks are cleared only when the counter wraps.
inline std::uint32_t next_stamp(std::vector<std::uint32_t>& marks, std::uint32_t& stamp) {
  if (++stamp == 0) {
    std::fill(marks.begin(), marks.end(), 0u);
    stamp = 1;
  }
  return stamp;
}

// Whether the block steps of a small run (fixed h, one process) hold a team
// of threads for a big step's substeps or run them on one: each way's wall
// time per particle-update, averaged over the big steps that took it, and
// the faster taken, the other again every kProbeEvery big steps (the host's
// cost of a cache line between cores changes within minutes). The first two
// big steps take one way each; a way not yet measured is taken next.
class TeamChoice {
 public:
  static constexpr std::uint64_t kProbeEvery = 16;
  bool hold() const {
    if (steps_ < 2) return steps_ == 0;
    const bool faster_held = seconds_per_update_[1] <= seconds_per_update_[0];
    return steps_ % kProbeEvery == 0 ? !faster_held : faster_held;
  }
  void record(bool held, double seconds, std::uint64_t updates) {
    ++steps_;
    held_steps_ += held ? 1 : 0;
    if (updates == 0) return;
    const int way = held ? 1 : 0;
    double& r = seconds_per_update_[way];
    const double now = seconds / static_cast<double>(updates);
    // A way taken again averages its recent steps; a way taken after the
    // other (a probe, a switch) starts from this step, its last figure
    // being from before the host may have changed.
    r = r == 0 || way != last_ ? now : 0.75 * r + 0.25 * now;
    last_ = way;
  }
  std::uint64_t steps() const { return steps_; }
  std::uint64_t held_steps() const { return held_steps_; }

 private:
  double seconds_per_update_[2] = {0, 0};  // one thread, held team
  std::uint64_t steps_ = 0, held_steps_ = 0;
  int last_ = -1;  // the way the last measured step took
};

// Block steps: what the substeps of one big step keep between them
// (block_steps.cpp). Nothing of it outlives the big step but the team choice
// (timings, no result), so checkpoints, taken between big steps, need none of it.
struct SubstepState {
  // Each particle's position at the start of its step: its position at any
  // tick of the step is x0 + (tick - start) dt_tick vh, whenever it is asked.
  std::vector<double> x0, y0, z0;
  std::vector<char> gone;          // accreted or ejected in this big step (removed at its end)
  std::vector<signed char> level;  // log2 of the step length it is counted at, -1: none
  std::vector<signed char> end_zeros;  // trailing zero bits of its step's end tick, -1: gone
  std::uint64_t count[31] = {};    // particles per level
  double speed[31] = {};           // largest |vh| on each level since it was last binned
  double shifted = 0;              // largest distance from where the grid binned it a wake-up left
  std::uint64_t binned[31] = {};   // tick each level was last binned (the grid build, or its rebin)
  bool any_gone = false;
  std::vector<std::uint32_t> cell_mark;
  std::uint32_t mark = 0;
  // The cells whose surroundings a substep's touched set already holds
  // (stamped with `centre`).
  std::vector<std::uint32_t> centre_mark;
  std::uint32_t centre = 0;
  std::vector<std::size_t> cells, touched, injector_cells;
  std::vector<std::size_t> live;  // the grid build's particles, where some are gone
  std::uint64_t rebuilds = 0;      // grid builds within big steps, since the Simulation was made
  TeamChoice team_choice;
};

class Simulation {
 public:
  explicit Simulation(const Scene& s, Spread spread = Spread::kThisProcess);
  Simulation(const Scene& s, Particles initial, Spread spread = Spread::kThisProcess);
  // Resumes a saved run: `saved` holds every field as it was after a step
  // (forces, limits and half-step values included), so neither boundaries nor
  // forces are applied again here; the next step() is the one the saved run
  // would have taken. Spread: every process passes the whole saved set.
  Simulation(const Scene& s, Particles saved, const SimulationState& state, Spread spread = Spread::kThisProcess);
  SimulationState state() const;

  // Spread over several processes: particles() are this process's own, in the
  // single-process order; gather_particles() (collective) brings all of them
  // to rank 0 (none stay elsewhere) for diagnostics and files, until the next
  // force evaluation hands them out again. Block steps, adaptive h and the
  // split viscosity share the force work instead: every process holds every
  // particle throughout and gather_particles() does nothing.
  bool spread() const { return dd_ != nullptr || share_ != nullptr; }
  void gather_particles();
  // Particles in the run (all processes) as of the last force evaluation.
  std::size_t total_particles() const;
  // Halo and migration counts of this process (nullptr on one process).
  const DecompositionCounts* decomposition() const;

  // Advances by one step of the global time-step (the minimum of the
  // per-particle limits, capped so as not to overrun `t_stop`). Returns dt.
  double step(double t_stop);
  // Steps until time() == t (exactly).
  void advance_to(double t);

  double time() const { return time_; }
  std::size_t steps() const { return steps_; }
  const Particles& particles() const { return p_; }
  Particles& particles() { return p_; }
  const Scene& scene() const { return scene_; }
  const Units& units() const { return units_; }
  const Binary& binary() const { return binary_; }
  const BoundaryCounts& counts() const { return counts_; }
  const ClampCounts& clamps() const { return clamps_; }
  const std::vector<Injector>& injectors() const { return injectors_; }
  const Hydro& hydro() const { return hydro_; }
  double particle_mass() const { return particle_mass_; }
  double next_dt() const { return dt_next_; }
  // Particle-updates (one particle's density and force evaluated once) since
  // this Simulation was made: p.size() per global step, the particles due in
  // each substep of a block step. For throughput figures; not checkpointed.
  std::uint64_t particle_updates() const { return particle_updates_; }
  // Particle positions evaluated since this Simulation was made: all of them
  // every global step; under block steps those a substep touches, and all at
  // each grid rebuild.
  std::uint64_t particle_drifts() const { return particle_drifts_; }
  // Block steps: neighbour grids built inside big steps (the first substep's
  // included), for throughput figures.
  std::uint64_t substep_grid_builds() const { return sub_.rebuilds; }
  // Block steps of a small run on several threads: the big steps that chose
  // between a held team and one thread, and those that held the team.
  const TeamChoice& team_choice() const { return sub_.team_choice; }
  // A work budget: once particle-updates plus particle-drifts exceed `n`
  // (0: no limit), the next force evaluation throws RuntimeError naming the
  // budget, the time, and the smallest particle step with the limit that sets
  // it. For runners that must stop a case that would otherwise only slow down
  // (a time-step that shrinks on many particles at once with block steps).
  void set_update_limit(std::uint64_t n) { update_limit_ = n; }
  // Split viscosity ([viscosity] integrator = "rkl2"): RKL2 stages taken since
  // this Simulation was made (each one viscous evaluation of all particles,
  // also counted in particle_updates()).
  std::uint64_t viscous_stages() const { return viscous_stages_; }
  // Which limit sets particle i's time-step: "Courant", "viscous" (C_v h^2/nu),
  // "force" (C_f sqrt(h/|a|)) or "energy" (C_u eps/|deps/dt|).
  std::string step_limiter(std::size_t i) const;

  Energies energies() const;
  Vec3 total_momentum() const;
  double angular_momentum_about_primary() const;
  DiagnosticsRow diagnostics(double accretion_rate) const;

 private:
  void init(Spread spread);
  void init_frame();         // what init() derives from the scene alone
  void apply_boundaries();   // accretion, ejection, injection (at synchronised time)
  void compute_forces();     // grid, hydro, external field, time-step limits
  // The same for the particles in `active` only (block steps: the caller
  // keeps grid_ valid for the current positions).
  void compute_forces(const ActiveSet& active);
  void external_acceleration(const ActiveSet* active = nullptr);
  void time_step_limits(const ActiveSet* active);  // force and energy limits; sets dt_next_
  double step_block(double t_stop);  // block_steps.cpp
  // The limiter's wake-up among `candidates` (block_steps.cpp); appends the woken to `woken`.
  void wake_up(std::uint64_t now, double tick_dt, const std::vector<std::size_t>& candidates,
               std::vector<std::size_t>& woken);
  // Block substeps (block_steps.cpp): positions at `now` from the step starts,
  // the grid rebuilt with its margin, the particles a substep touches.
  void drift_to(std::uint64_t now, double tick_dt, const std::vector<std::size_t>* which);
  void drift_one(std::size_t i, std::uint64_t now, double tick_dt, bool periodic);
  void rebuild_substep_grid(std::uint64_t now, double tick_dt);
  void check_substep_bound(std::uint64_t now, double tick_dt) const;
  double substep_displacement_bound(std::uint64_t now, double tick_dt) const;
  void inject_block(std::uint64_t now, double tick_dt, std::vector<std::size_t>& injected);
  std::vector<std::size_t> injector_neighbours(std::uint64_t now, double tick_dt);  // drifted to now
  // Velocity and energy of particle i at `now` (its position too where
  // `drift`): closing values where its step ends, else predicted.
  void predict_one(std::size_t i, std::uint64_t now, double tick_dt, bool periodic, bool drift);
  // Block steps on domains (block_domains.cpp): the big step's start and end,
  // a substep's gather and the ghosts it reads.
  void begin_big_step_on_domains();
  void end_big_step_on_domains(const BoundaryCounts& before);
  std::vector<double> injector_positions(std::uint64_t now, double tick_dt);
  void gather_substep(const std::vector<double>& near, const ActiveSet& ending, const std::vector<std::size_t>& woken);
  void import_ghosts(std::uint64_t now, double tick_dt, int rings);
  void add_hydro_clamps();           // the hydro's floor counts of its last compute()
  void drift(double dt);             // all particles with their half-step velocities
  // Split viscosity: velocities and thermal energies advanced over tau by the
  // viscous terms alone, RKL2 (super_time_stepping.cpp); no-op otherwise.
  void viscous_substep(double tau);
  void wrap_periodic();              // positions back into the box along its periodic axes

  Scene scene_;
  Units units_;
  Binary binary_;
  Domain domain_;
  Hydro hydro_;
  NeighbourGrid grid_;
  NeighbourGrid ghost_grid_;  // block steps on domains: a substep's touched particles and ghosts
  SubstepState sub_;
  Particles p_;
  std::vector<Injector> injectors_;
  BoundaryCounts counts_;
  ClampCounts clamps_;
  ClampCounts clamps_summed_;  // spread over domains: clamps_ as of the last sum over the processes
  std::uint64_t first_injected_id_ = 0;  // id of the first particle the last apply_boundaries() made
  double particle_mass_ = 0;
  double u_injection_ = 0;
  double time_ = 0;
  double dt_next_ = 0;
  std::size_t steps_ = 0;
  std::uint64_t next_id_ = 0;
  std::uint64_t particle_updates_ = 0;
  std::uint64_t update_limit_ = 0;
  std::uint64_t particle_drifts_ = 0;
  std::uint64_t viscous_stages_ = 0;
  void check_update_limit() const;
  bool coriolis_ = false;
  // Spread runs only (shared, not copied: a spread Simulation is never copied).
  std::shared_ptr<DomainDecomposition> dd_;
  // Block steps, adaptive h or split viscosity: every process holds every
  // particle, the force work is cut (ForceShare); particles() are then all of
  // them on every process.
  std::shared_ptr<ForceShare> share_;
  void spread_over_processes(Spread spread);
  void compute_hydro(const ActiveSet* active);  // hydro_.compute, its work cut when shared
  HydroShare share_of(const ActiveSet* active);  // this process's cut of `active` (all: nullptr)
};

}  // namespace sphdisc
