#pragma once
// The speed/accuracy trade: one scene run over a ladder of
// numerical choices, each timed and compared, on what users look at, with the
// most accurate run of the ladder (its first entry, the reference):
//   line_l1     L1 difference of the line profiles at the scene's [observe]
//               phases, on the reference's velocity axis: sum over bins of
//               |f - f_ref| dv, averaged over phases (profiles have unit area,
//               so 0 <= line_l1 <= 2);
//   map_corr    Pearson correlation of the model Doppler maps on one grid;
//   r_mean      mass-weighted mean radius of the disc particles
//               (measure_structure), relative error;
//   mdot        accretion rate as a fraction of the injection rate: the mean
//               accretion rate (particles per unit time) over the last orbit, or
//               over the whole run if it is shorter, divided by the injected
//               count over the run time. Relative error. The rate in g/s is
//               tabulated too but not compared: the mass a run transfers scales
//               with its particle mass h^3 and its injection rate ~ v_inj / h.
// error = max(line_l1, 1 - map_corr, |dr/r|, |dmdot/mdot|) orders the runs; the
// Pareto front is the set of runs that no other run beats in both wall time and
// error.
//
// Knobs of a ladder entry: h (the accretion radius is kept at the scene's
// value in code units, so h changes resolution, not the inner boundary), the
// time-step factor (courant, with force_factor and energy_factor scaled by the
// same ratio so that whichever limit binds is tightened or relaxed alike), the
// kernel, and the time-stepping scheme, passed as [time] stepping (every entry
// sets it, whatever the scene says). kSteppingSchemes lists the schemes; the
// reference uses the first ("global": every particle on the smallest step, the
// most accurate), and the h and Courant rungs are run with each scheme, so a
// new scheme joins the ladders by adding its name there.
#include <string>
#include <vector>

#include "sphdisc/kernel.hpp"

namespace sphdisc::studies {

inline const std::vector<std::string> kSteppingSchemes = {"global", "block"};

struct LadderEntry {
  std::string name;        // e.g. "h0.0100_c0.30_m4_global"
  double h = 0;
  double courant = 0;      // [time] courant; force/energy factors scaled alike
  KernelKind kernel = KernelKind::kM4CubicSpline;
  std::string stepping = "global";
  // 0: the paper's fixed h; > 0: adaptive h with this target neighbour number
  // (h then sets the particle mass and the bounds, see docs/physics.md).
  double neighbours = 0;
  // "section.key=value" overrides that make the base scene this entry.
  std::vector<std::string> overrides(double base_courant, double base_force, double base_energy,
                                     double accretion_radius) const;
};

// Ladders relative to the scene's h0 and courant C0 (reference first, m4 and
// "global" unless said):
//  quick: ref (h0, C0/2); (h0, C0) global and block; (h0, C0, wendland_c2);
//         (1.5 h0, C0); (2 h0, C0); adaptive h, 12 neighbours, at (h0, C0)
//         with block steps                                               7 runs
//  full:  ref (0.5 h0, C0/2); h in {0.5, 0.75, 1, 1.5, 2} h0 at C0 and C in
//         {C0/2, 1.5 C0} at h0, each global and block; wendland_c2 at (h0, C0)
//         and (1.5 h0, C0); adaptive h (block steps) with 12 neighbours at
//         h0 and 1.5 h0 and with 58 at h0                                20 runs
std::vector<LadderEntry> make_ladder(const std::string& ladder, double h0, double courant0);

struct TradeoffOptions {
  std::string ladder = "quick";         // quick | full
  double end_time = -1;                 // < 0: the scene's [time] end
  std::vector<std::string> overrides;   // applied to the scene before each entry's own
  bool progress = true;                 // one line per run on stderr
  bool keep_runs = false;               // keep each run's snapshot and diagnostics
};

struct TradeoffRow {
  LadderEntry entry;
  double wall_s = 0;          // simulation wall time (run_scene), no observables
  std::size_t steps = 0;
  std::size_t particles = 0;  // at the end
  std::size_t disc_particles = 0;
  double r_mean = 0;          // d12
  double mdot_g_s = 0;
  double mdot_frac = 0;       // accretion rate / injection rate
  double line_l1 = 0;
  double map_corr = 1;
  double r_mean_err = 0;      // relative
  double mdot_err = 0;        // relative
  double error = 0;           // max of the four (see above)
  bool pareto = false;
};

struct TradeoffResult {
  std::string scene;
  double end_time = 0;
  int threads = 1;
  std::vector<TradeoffRow> rows;  // rows[0] is the reference
  std::vector<std::string> files;
};

// Runs the ladder of `scene_path` into out_dir (runs/<name>/ while running,
// removed afterwards unless keep_runs), writes tradeoff.csv and tradeoff.png.
// Throws InputError for an unknown ladder or a scene the overrides break.
TradeoffResult run_tradeoff(const std::string& scene_path, const TradeoffOptions& opt,
                            const std::string& out_dir);

// Marks rows[i].pareto: no other row has wall_s <= and error <= with one strictly.
void mark_pareto(std::vector<TradeoffRow>& rows);

std::string tradeoff_csv(const TradeoffResult& r);
// Reads a tradeoff.csv back (for re-plotting). Throws InputError naming the
// file, the line and the column on anything it cannot read.
TradeoffResult read_tradeoff_csv(const std::string& path);
// Error (log) against wall time (log), one dot per run: reference black, m4
// blue, wendland_c2 orange; the Pareto front joined by a green line.
void write_tradeoff_png(const std::string& path, const TradeoffResult& r);

// Error measures, exposed for tests.
double profiles_l1(const std::vector<double>& a, const std::vector<double>& b, double dv, std::size_t n_phases);
double correlation(const std::vector<double>& a, const std::vector<double>& b);

}  // namespace sphdisc::studies
