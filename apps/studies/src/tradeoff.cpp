// The speed/accuracy trade: see tradeoff.hpp for what is measured and how.
#include "sphdisc/studies/tradeoff.hpp"

#include "sphdisc/observe/compare.hpp"
#include "sphdisc/output_claim.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "sphdisc/ensemble.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/files.hpp"
#include "sphdisc/observe/line_profiles.hpp"
#include "sphdisc/observe/products.hpp"
#include "sphdisc/observe/snapshot.hpp"
#include "sphdisc/observe/structure.hpp"
#include "sphdisc/observe/tomography.hpp"
#include "sphdisc/output.hpp"
#include "sphdisc/processes.hpp"
#include "sphdisc/scene.hpp"

namespace sphdisc::studies {
// The study is built on the observables: line profiles, maps, structure, CSV.
using namespace sphdisc::observe;

namespace {

std::string g(double v, const char* f = "%.6g") {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

// |a - ref| / |ref|; where the reference is 0, 0 if a is 0 too, else 1.
double rel_err(double a, double ref) {
  if (ref != 0) return std::abs(a - ref) / std::abs(ref);
  return a == 0 ? 0.0 : 1.0;
}

// The injected count of the last row of a diagnostics CSV (column "injected").
std::size_t last_injected(const std::string& path) {
  const CsvTable t = read_csv(path, "the diagnostics CSV");
  const std::size_t col = t.require("injected");
  return t.rows.empty() ? 0 : static_cast<std::size_t>(t.number(t.rows.size() - 1, col));
}

struct Observed {
  std::vector<double> profiles;  // phases x bins
  std::vector<double> map;
  std::size_t n_disc = 0;
  double r_mean = 0, mdot_g_s = 0, mdot_frac = 0;
};

}  // namespace

std::vector<std::string> LadderEntry::overrides(double base_courant, double base_force,
                                                double base_energy, double accretion_radius) const {
  const double f = courant / base_courant;
  std::vector<std::string> o = {
      "sph.h=" + g(h, "%.17g"),
      "sph.kernel=\"" + std::string(kernel_name(kernel)) + "\"",
      "time.courant=" + g(courant, "%.17g"),
      "time.force_factor=" + g(std::min(1.0, base_force * f), "%.17g"),
      "time.energy_factor=" + g(std::min(1.0, base_energy * f), "%.17g"),
      "boundaries.accretion_radius_h=" + g(accretion_radius / h, "%.17g"),
  };
  o.push_back(neighbours > 0 ? "sph.smoothing=\"adaptive\"" : "sph.smoothing=\"fixed\"");
  if (neighbours > 0) o.push_back("sph.target_neighbours=" + g(neighbours, "%.17g"));
  // Always explicit (and last): a scene may choose either scheme itself.
  o.push_back("time.stepping=\"" + stepping + "\"");
  return o;
}

std::vector<LadderEntry> make_ladder(const std::string& ladder, double h0, double c0) {
  struct K { double hf, cf; KernelKind k; bool every_scheme; double neighbours = 0; };
  std::vector<K> ks;
  const auto m4 = KernelKind::kM4CubicSpline, wc2 = KernelKind::kWendlandC2;
  if (ladder == "quick") {
    ks = {{1, 0.5, m4, false}, {1, 1, m4, true}, {1, 1, wc2, false}, {1.5, 1, m4, false}, {2, 1, m4, false},
          {1, 1, m4, false, 12}};
  } else if (ladder == "full") {
    ks = {{0.5, 0.5, m4, false}, {0.5, 1, m4, true}, {0.75, 1, m4, true}, {1, 1, m4, true},
          {1.5, 1, m4, true},    {2, 1, m4, true},   {1, 0.5, m4, true},  {1, 1.5, m4, true},
          {1, 1, wc2, false},    {1.5, 1, wc2, false},  {1, 1, m4, false, 12}, {1.5, 1, m4, false, 12},
          {1, 1, m4, false, 58}};
  } else {
    throw InputError("--ladder " + ladder + ": expected quick or full");
  }
  std::vector<LadderEntry> out;
  for (std::size_t j = 0; j < ks.size(); ++j) {
    const K& k = ks[j];
    // The reference and the kernel rungs use the first scheme (global, the
    // most accurate); the others are run with every scheme.
    const std::size_t n_schemes = j > 0 && k.every_scheme ? kSteppingSchemes.size() : 1;
    for (std::size_t si = 0; si < n_schemes; ++si) {
      LadderEntry e;
      e.h = k.hf * h0;
      e.courant = std::min(1.0, k.cf * c0);
      e.kernel = k.k;
      e.stepping = kSteppingSchemes[si];
      e.neighbours = k.neighbours;
      if (k.neighbours > 0) e.stepping = "block";  // adaptive rungs: the default scene's scheme
      e.name = "h" + g(e.h, "%.4f") + "_c" + g(e.courant, "%.3f") + "_" + kernel_name(e.kernel) + "_" + e.stepping;
      if (k.neighbours > 0) e.name += "_adaptive" + g(k.neighbours, "%.0f");
      out.push_back(e);
    }
  }
  return out;
}

double profiles_l1(const std::vector<double>& a, const std::vector<double>& b, double dv,
                   std::size_t n_phases) {
  if (a.size() != b.size() || n_phases == 0) throw RuntimeError("profiles_l1: shapes differ");
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += std::abs(a[i] - b[i]);
  return s * dv / static_cast<double>(n_phases);
}

double correlation(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size() || a.empty()) throw RuntimeError("correlation: shapes differ");
  // Two flat maps are the same map (r = 1); one flat map correlates with nothing.
  auto flat = [](const std::vector<double>& v) {
    return std::all_of(v.begin(), v.end(), [&](double x) { return x == v[0]; });
  };
  if (flat(a) || flat(b)) return flat(a) && flat(b) ? 1.0 : 0.0;
  return pearson_correlation(a, b);
}

void mark_pareto(std::vector<TradeoffRow>& rows) {
  for (auto& r : rows) {
    r.pareto = true;
    for (const auto& o : rows) {
      if (&o == &r) continue;
      const bool le = o.wall_s <= r.wall_s && o.error <= r.error;
      const bool lt = o.wall_s < r.wall_s || o.error < r.error;
      if (le && lt) {
        r.pareto = false;
        break;
      }
    }
  }
}

namespace {
// One ladder entry's result as it travels to the root (ensemble.hpp): what
// the run measured, its profiles and map; the errors are scored there.
std::string pack(const TradeoffRow& w, const Observed& ob) {
  ensemble::Record r;
  r.put(w.wall_s).put(static_cast<std::uint64_t>(w.steps)).put(static_cast<std::uint64_t>(w.particles));
  r.put(static_cast<std::uint64_t>(ob.n_disc)).put(ob.r_mean).put(ob.mdot_g_s).put(ob.mdot_frac);
  r.put(ob.profiles).put(ob.map);
  return r.bytes();
}

void unpack(const std::string& bytes, TradeoffRow& w, Observed& ob) {
  ensemble::Reader r(bytes);
  w.wall_s = r.f64();
  w.steps = r.u64();
  w.particles = r.u64();
  ob.n_disc = r.u64();
  ob.r_mean = r.f64();
  ob.mdot_g_s = r.f64();
  ob.mdot_frac = r.f64();
  ob.profiles = r.f64s();
  ob.map = r.f64s();
}

// The row's measures and its errors against the reference.
void score(TradeoffRow& row, const Observed& ob, const Observed& ref, double dv_kms, std::size_t n_phases) {
  row.disc_particles = ob.n_disc;
  row.r_mean = ob.r_mean;
  row.mdot_g_s = ob.mdot_g_s;
  row.mdot_frac = ob.mdot_frac;
  row.line_l1 = profiles_l1(ob.profiles, ref.profiles, dv_kms, n_phases);
  row.map_corr = correlation(ob.map, ref.map);
  row.r_mean_err = rel_err(ob.r_mean, ref.r_mean);
  row.mdot_err = rel_err(ob.mdot_frac, ref.mdot_frac);
  row.error = std::max({row.line_l1, 1.0 - row.map_corr, row.r_mean_err, row.mdot_err});
}
}  // namespace

TradeoffResult run_tradeoff(const std::string& scene_path, const TradeoffOptions& opt,
                            const std::string& out_dir) {
  namespace fs = std::filesystem;
  const bool root = processes::job_rank() == 0;
  // Every process reads the scene and every entry's scene before any run, so
  // that a bad one is reported once (ensemble::agree) and before hours of runs.
  Scene base;
  double end = 0;
  std::vector<LadderEntry> ladder;
  std::vector<Scene> scenes;
  ObserveConfig cfg;
  ensemble::agree([&] {
    base = load_scene(scene_path, opt.overrides);
    // The h rungs must compare one stream at several resolutions: the paper's
    // injector layout scales the stream's width and mass flux with h, the nozzle
    // does not. The paper layout is laddered only when asked for by name.
    const bool paper_asked = std::any_of(opt.overrides.begin(), opt.overrides.end(), [](const std::string& o) {
      return o.rfind("injection.layout=", 0) == 0;
    });
    if (base.injection && base.injector_layout == InjectorLayout::kPaper && !paper_asked)
      throw InputError(base.source + ": [injection] layout: the tradeoff ladder needs \"nozzle\" (the paper "
                       "layout ties the stream's width and mass flux to h, so its h rungs compare different "
                       "streams); use a nozzle scene such as data/scenes/default.toml, or --set "
                       "'injection.layout=\"paper\"' to ladder the paper layout anyway");
    end = opt.end_time > 0 ? opt.end_time : base.end_time;
    ladder = make_ladder(opt.ladder, base.h, base.courant);
    toml::table observe_table;
    if (!base.foreign_toml.empty()) observe_table = toml::parse(base.foreign_toml);
    cfg = observe_config_from_toml(observe_table, base.source);
    validate(cfg, base.source);
    for (const LadderEntry& e : ladder) {
      std::vector<std::string> ov = opt.overrides;
      for (const auto& o : e.overrides(base.courant, base.force_factor, base.energy_factor,
                                       base.accretion_radius()))
        ov.push_back(o);
      for (const char* o : {"time.snapshot_interval=0", "time.snapshots=[]", "time.checkpoint_wall_s=0",
                            "time.checkpoint_interval=0"})
        ov.push_back(o);
      ov.push_back("time.end=" + g(end, "%.17g"));
      scenes.push_back(load_scene(scene_path, ov));
    }
    if (root) fs::create_directories(out_dir);
  });

  TradeoffResult res;
  res.scene = scene_path;
  res.end_time = end;
  res.threads = omp_get_max_threads();
  // The reference (entry 0, always the root's) sets the velocity axis and the
  // map grid every entry is observed on.
  VelocityAxis axis;
  MapGrid grid;
  auto set_axes = [&](double vmax) {
    axis = VelocityAxis::symmetric(vmax, cfg.velocity_bins);
    grid = MapGrid{cfg.map_pixels ? cfg.map_pixels : cfg.velocity_bins,
                   cfg.map_velocity_max_kms > 0 ? cfg.map_velocity_max_kms : vmax};
  };
  double vmax = cfg.velocity_max_kms;
  Observed ref;
  auto progress = [&](std::size_t k, const TradeoffRow& row) {
    if (opt.progress && root)
      std::fprintf(stderr, "tradeoff %zu/%zu %s: %.1f s, %zu steps, %zu particles, error %.4g\n", k + 1,
                   ladder.size(), ladder[k].name.c_str(), row.wall_s, row.steps, row.particles, row.error);
  };
  // Each process runs the entries it owns, one process each; the root
  // observes its own at once, the others once the reference's axis is known.
  ensemble::Gather gather(ladder.size());
  struct Waiting {
    std::size_t k;
    TradeoffRow row;
    Observed ob;
    Emitters em;
  };
  std::vector<Waiting> waiting;
  for (std::size_t k = 0; k < ladder.size(); ++k) {
    if (!ensemble::owns(k)) continue;
    const processes::RunAlone alone;
    const LadderEntry& e = ladder[k];
    const std::string dir = (fs::path(out_dir) / "runs" / e.name).string();
    RunOptions ro;
    ro.progress = false;
    const RunSummary sum = run_scene(scenes[k], dir, ro);
    if (sum.snapshots.empty()) throw RuntimeError(e.name + ": the run wrote no snapshot");

    const Snapshot snap = read_snapshot(sum.snapshots.back());
    TradeoffRow row;
    row.entry = e;
    row.wall_s = sum.wall_s;
    row.steps = sum.steps;
    row.particles = sum.final_particles;
    Observed ob;
    const auto pm = measure_particles(snap);
    const auto st = measure_structure(snap, pm);
    ob.n_disc = st.n_disc;
    // No disc yet: radius 0 (a missing disc against a present one is error 1).
    ob.r_mean = st.n_disc > 0 && std::isfinite(st.r_mean) ? st.r_mean : 0.0;
    const auto acc = summarise_accretion(read_diagnostics(sum.diagnostics), snap.time);
    ob.mdot_g_s = std::isfinite(acc.mean_rate_g_s) ? acc.mean_rate_g_s : 0.0;
    // The mass a run transfers through L1 scales with its particle mass and h
    // (particles of h^3 made at a rate ~ v_inj / h): compare the accretion rate
    // as a fraction of the mean injection rate, which does not.
    const double inj_rate = static_cast<double>(last_injected(sum.diagnostics)) / snap.time;
    ob.mdot_frac = inj_rate > 0 && std::isfinite(acc.mean_rate) ? acc.mean_rate / inj_rate : 0.0;
    Emitters em = make_emitters(snap, cfg.emission);
    if (!opt.keep_runs) fs::remove_all(dir);
    if (k == 0) {
      if (vmax == 0)
        vmax = std::ceil(1.05 * max_radial_speed_kms(em, cfg.observer, cfg.emission.instrumental_fwhm_kms,
                                                     0.995) / 50.0) * 50.0;
      set_axes(vmax);
    }
    if (!root) {
      waiting.push_back({k, row, std::move(ob), std::move(em)});
      continue;
    }
    ob.profiles = line_profiles(em, cfg.observer, cfg.phases, axis, cfg.emission.instrumental_fwhm_kms).flux;
    ob.map = model_doppler_map(em, cfg.observer, grid).image;
    if (k == 0) ref = ob;
    score(row, ob, ref, axis.dv_kms, cfg.phases.size());
    progress(k, row);
    gather.put(k, pack(row, ob));
  }
  {
    ensemble::Record r;
    r.put(vmax);
    set_axes(ensemble::Reader(ensemble::broadcast(r.bytes())).f64());
  }
  for (auto& w : waiting) {
    w.ob.profiles = line_profiles(w.em, cfg.observer, cfg.phases, axis, cfg.emission.instrumental_fwhm_kms).flux;
    w.ob.map = model_doppler_map(w.em, cfg.observer, grid).image;
    gather.put(w.k, pack(w.row, w.ob));
  }
  gather.finish();
  if (!root) return res;
  // The rows in ladder order, scored against the reference.
  for (std::size_t k = 0; k < ladder.size(); ++k) {
    TradeoffRow row;
    row.entry = ladder[k];
    Observed ob;
    unpack(gather.get(k), row, ob);
    score(row, ob, ref, axis.dv_kms, cfg.phases.size());
    if (!ensemble::owns(k)) progress(k, row);
    res.rows.push_back(row);
  }
  if (!opt.keep_runs) {
    std::error_code ec;
    fs::remove(fs::path(out_dir) / "runs", ec);  // only if empty
  }
  mark_pareto(res.rows);
  const std::string csv = (fs::path(out_dir) / "tradeoff.csv").string();
  write_file_atomically(csv, csv_run_comment() + tradeoff_csv(res));
  res.files.push_back(csv);
  const std::string png = (fs::path(out_dir) / "tradeoff.png").string();
  write_tradeoff_png(png, res);
  res.files.push_back(png);
  return res;
}

std::string tradeoff_csv(const TradeoffResult& r) {
  std::ostringstream o;
  o << "# sphdisc tradeoff: scene " << r.scene << ", end " << g(r.end_time) << ", threads " << r.threads
    << "; errors against the first row (the reference)\n";
  o << "name,h,courant,kernel,stepping,neighbours,wall_s,steps,particles,disc_particles,r_mean,mdot_g_s,mdot_frac,"
       "line_l1,map_corr,r_mean_err,mdot_err,error,pareto,reference\n";
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    const auto& w = r.rows[i];
    o << w.entry.name << ',' << g(w.entry.h) << ',' << g(w.entry.courant) << ',' << kernel_name(w.entry.kernel)
      << ',' << w.entry.stepping << ',' << g(w.entry.neighbours) << ',' << g(w.wall_s, "%.3f") << ',' << w.steps << ',' << w.particles << ','
      << w.disc_particles << ',' << g(w.r_mean) << ',' << g(w.mdot_g_s) << ',' << g(w.mdot_frac) << ',' << g(w.line_l1) << ','
      << g(w.map_corr) << ',' << g(w.r_mean_err) << ',' << g(w.mdot_err) << ',' << g(w.error) << ','
      << (w.pareto ? 1 : 0) << ',' << (i == 0 ? 1 : 0) << '\n';
  }
  return o.str();
}

TradeoffResult read_tradeoff_csv(const std::string& path) {
  const CsvTable t = read_csv(path, "a tradeoff.csv written by sphdisc tradeoff");
  TradeoffResult r;
  for (const auto& line : t.comments) {
    const auto sc = line.find("scene "), en = line.find(", end "), th = line.find(", threads ");
    if (sc != std::string::npos && en != std::string::npos && th != std::string::npos) {
      r.scene = line.substr(sc + 6, en - sc - 6);
      r.end_time = std::atof(line.c_str() + en + 6);
      r.threads = std::atoi(line.c_str() + th + 10);
    }
  }
  for (const char* want : {"name", "h", "courant", "kernel", "stepping", "wall_s", "error", "pareto"})
    t.require(want);
  for (std::size_t row = 0; row < t.rows.size(); ++row) {
    const auto& cells = t.rows[row];
    auto fail = [&](const std::string& what) {
      throw InputError(path + ": line " + std::to_string(t.line[row]) + ": " + what);
    };
    if (cells.size() != t.header.size())
      fail("expected " + std::to_string(t.header.size()) + " cells, got " + std::to_string(cells.size()));
    auto cell = [&](const std::string& name) -> const std::string& { return cells[t.column(name)]; };
    auto num = [&](const std::string& name, double def) {
      const std::size_t c = t.column(name);
      return c == CsvTable::npos ? def : t.number(row, c);
    };
    TradeoffRow w;
    w.entry.name = cell("name");
    w.entry.h = num("h", 0);
    w.entry.courant = num("courant", 0);
    try {
      w.entry.kernel = kernel_from_name(cell("kernel"));
    } catch (const std::exception&) {
      fail("column kernel: expected m4 or wendland_c2, got \"" + cell("kernel") + "\"");
    }
    w.entry.stepping = cell("stepping");
    w.entry.neighbours = num("neighbours", 0);
    w.wall_s = num("wall_s", 0);
    w.steps = static_cast<std::size_t>(num("steps", 0));
    w.particles = static_cast<std::size_t>(num("particles", 0));
    w.disc_particles = static_cast<std::size_t>(num("disc_particles", 0));
    w.r_mean = num("r_mean", 0);
    w.mdot_g_s = num("mdot_g_s", 0);
    w.mdot_frac = num("mdot_frac", 0);
    w.line_l1 = num("line_l1", 0);
    w.map_corr = num("map_corr", 1);
    w.r_mean_err = num("r_mean_err", 0);
    w.mdot_err = num("mdot_err", 0);
    w.error = num("error", 0);
    w.pareto = num("pareto", 0) != 0;
    r.rows.push_back(w);
  }
  if (r.rows.empty()) throw InputError(path + ": no rows (expected a tradeoff.csv written by sphdisc tradeoff)");
  return r;
}

}  // namespace sphdisc::studies
