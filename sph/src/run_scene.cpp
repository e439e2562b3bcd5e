// The run loop: a scene from t = 0 (or a checkpoint) to its end, writing
// snapshots, diagnostics and restart checkpoints as it goes (output.hpp).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "domain_decomposition.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/health.hpp"
#include "sphdisc/output.hpp"
#include "sphdisc/processes.hpp"

namespace sphdisc {
namespace {

std::string hms(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  char buf[32];
  const long t = std::lround(s);
  if (t >= 3600) std::snprintf(buf, sizeof buf, "%ldh%02ldm", t / 3600, (t / 60) % 60);
  else if (t >= 60) std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
  else std::snprintf(buf, sizeof buf, "%lds", t);
  return buf;
}

std::string snapshot_path(const std::string& dir, std::size_t k) {
  char name[64];
  std::snprintf(name, sizeof name, "snapshot_%03zu.h5", k);
  return (std::filesystem::path(dir) / name).string();
}

// Partial files of a run that was killed: never final names, safe to remove.
void remove_stale_temporaries(const std::string& dir) {
  std::error_code ec;
  std::vector<std::filesystem::path> stale;
  for (std::filesystem::directory_iterator it(dir, ec), e; !ec && it != e; it.increment(ec)) {
    const std::string n = it->path().filename().string();
    if (n.find(".tmp.") != std::string::npos &&
        (n.rfind("snapshot_", 0) == 0 || n.rfind("checkpoint_", 0) == 0 ||
         n.rfind("diagnostics.csv", 0) == 0 || n.rfind("diagnostic_", 0) == 0))
      stale.push_back(it->path());
  }
  for (const auto& p : stale) std::filesystem::remove(p, ec);
}

std::string read_text_file(const std::string& path, bool& ok) {
  std::ifstream in(path, std::ios::binary);
  ok = static_cast<bool>(in);
  std::stringstream ss;
  if (ok) ss << in.rdbuf();
  return ss.str();
}

}  // namespace

RunSummary run_scene(const Scene& scene, const std::string& out_dir, const RunOptions& opt) {
  refuse_if_too_large(scene, estimate_memory(scene));
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec || !std::filesystem::is_directory(out_dir))
    throw IoError(out_dir + ": cannot create output directory");
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();

  SceneSource source = opt.scene_source;
  bool have_source = !source.text.empty();
  if (!have_source) {
    source.path = scene.source;
    source.text = read_text_file(scene.source, have_source);
  }
  const double ck_wall = opt.checkpoint_wall_s >= 0 ? opt.checkpoint_wall_s : scene.checkpoint_wall_s;
  const double ck_every = opt.checkpoint_interval >= 0 ? opt.checkpoint_interval : scene.checkpoint_interval;
  const auto next_multiple = [](double t, double every) {
    return every > 0 ? (std::floor(t / every) + 1.0) * every : HUGE_VAL;
  };

  // Spread over processes, rank 0 writes every file (from particles gathered
  // to it) and the others none; all take each step and each gather together.
  const Spread spread = opt.spread ? Spread::kAllProcesses : Spread::kThisProcess;
  std::unique_ptr<Simulation> sim_ptr;
  RunLoopState L;
  RunSummary out;
  if (opt.resume) {
    sim_ptr = std::make_unique<Simulation>(scene, opt.resume->particles, opt.resume->state, spread);
    L = opt.resume->loop;
    if (!sim_ptr->spread() || processes::is_root()) remove_stale_temporaries(out_dir);
    for (std::size_t k = 0; k < L.next_output; ++k) out.snapshots.push_back(snapshot_path(out_dir, k));
  } else {
    sim_ptr = std::make_unique<Simulation>(scene, spread);
    sim_ptr->gather_particles();
    L.rows = {sim_ptr->diagnostics(0.0)};
    L.next_diagnostics = scene.diagnostics_interval;
    L.next_checkpoint = next_multiple(0.0, ck_every);
  }
  Simulation& sim = *sim_ptr;
  const bool writes = !sim.spread() || processes::is_root();
  out.diagnostics = (std::filesystem::path(out_dir) / "diagnostics.csv").string();
  if (writes) write_diagnostics_csv(out.diagnostics, L.rows);

  std::vector<std::string> written;  // checkpoints of this process, oldest first
  for (const auto& c : list_checkpoints(out_dir)) written.insert(written.begin(), c);
  auto checkpoint = [&] {
    if (!have_source || !writes) return;
    const std::string path = (std::filesystem::path(out_dir) / checkpoint_file_name(sim.steps())).string();
    write_checkpoint(path, sim, L, source);
    out.last_checkpoint = path;
    written.erase(std::remove(written.begin(), written.end(), path), written.end());
    written.push_back(path);
    // Only after the new one is in place: the newest kept ones are the fallback.
    while (written.size() > static_cast<std::size_t>(std::max(2, opt.checkpoints_kept))) {
      std::filesystem::remove(written.front(), ec);
      written.erase(written.begin());
    }
  };
  // A failed health check: the state as it is, for inspection, beside the last
  // good checkpoint (kept), then one line saying where both are.
  auto fail_health = [&](const RuntimeError& e) {
    char name[64];
    std::snprintf(name, sizeof name, "diagnostic_%012zu.h5", sim.steps());
    const std::string diag = (std::filesystem::path(out_dir) / name).string();
    std::string where;
    try {
      write_snapshot(diag, sim);
      where = "; diagnostic snapshot " + diag;
    } catch (const Error& w) {
      where = std::string("; no diagnostic snapshot (") + w.what() + ")";
    }
    const auto cks = list_checkpoints(out_dir);
    where += cks.empty() ? "; no checkpoint written yet"
                         : "; last good checkpoint " + cks.front() + " (sphdisc simulate --resume " + out_dir + ")";
    throw HealthError(scene.source + ": " + e.what() + where);
  };
  auto checked = [&](auto&& f) {
    try {
      f();
    } catch (const RuntimeError& e) {  // health, or a time-step that collapsed to zero inside step()
      if (sim.spread()) {
        // The other processes may wait in a collective: the message, then
        // every process ended at once (the last checkpoint resumes the run).
        const auto cks = list_checkpoints(out_dir);
        std::fprintf(stderr, "sphdisc: error: %s: process %d of %d: %s%s\n", scene.source.c_str(), processes::rank(),
                     processes::size(), e.what(),
                     cks.empty() ? "" : ("; last good checkpoint " + cks.front()).c_str());
        std::fflush(stderr);
        processes::abort_all(static_cast<int>(e.code()));
      }
      fail_health(e);
    }
  };
  checked([&] { check_health(sim); });

  const std::vector<double> outputs = scene.output_times();
  auto last_print = t0;
  auto last_checkpoint_wall = t0;
  std::size_t steps_at_print = sim.steps();
  double sim_at_print = sim.time();
  const double end = scene.end_time;
  while (sim.time() < end) {
    const double t_stop = std::min({outputs[L.next_output], L.next_diagnostics, end});
    checked([&] {
      sim.step(t_stop);
      if (opt.after_step) opt.after_step(sim);
      check_health(sim);
    });
    auto now = clock::now();
    int stop_signal = opt.stop ? static_cast<int>(*opt.stop) : 0;
    const bool due_sim = sim.time() >= L.next_checkpoint;
    bool due_wall = ck_wall > 0 && std::chrono::duration<double>(now - last_checkpoint_wall).count() >= ck_wall;
    if (sim.spread()) {  // one process's clock or signal decides for all
      const bool w = due_wall;
      due_wall = DomainDecomposition::any_all(w);
      stop_signal = static_cast<int>(DomainDecomposition::max_all(stop_signal));
    }
    const bool stop = stop_signal != 0;
    const bool writing = sim.time() >= L.next_diagnostics || sim.time() >= end ||
                         (L.next_output < outputs.size() && sim.time() >= outputs[L.next_output]) ||
                         ((due_sim || due_wall || stop) && sim.time() < end);
    if (writing) sim.gather_particles();
    if (sim.time() >= L.next_diagnostics || sim.time() >= end) {
      const double span = sim.time() - L.t_last_diagnostics;
      const double rate = span > 0 ? (sim.counts().accreted - L.accreted_at_last) / span : 0.0;
      L.rows.push_back(sim.diagnostics(rate));
      L.accreted_at_last = sim.counts().accreted;
      L.t_last_diagnostics = sim.time();
      while (L.next_diagnostics <= sim.time())
        L.next_diagnostics = static_cast<double>(++L.diagnostics_count) * scene.diagnostics_interval;
      if (writes) write_diagnostics_csv(out.diagnostics, L.rows);
    }
    if (L.next_output < outputs.size() && sim.time() >= outputs[L.next_output]) {
      const std::string path = snapshot_path(out_dir, L.next_output);
      if (writes) write_snapshot(path, sim);
      out.snapshots.push_back(path);
      ++L.next_output;
    }
    if ((due_sim || due_wall || stop) && sim.time() < end) {
      if (due_sim) L.next_checkpoint = next_multiple(sim.time(), ck_every);
      checkpoint();
      last_checkpoint_wall = clock::now();
    }
    if (stop) {
      out.stopped_by_signal = stop_signal;
      if (opt.progress) std::fprintf(stderr, "\n");
      break;
    }
    now = clock::now();
    const double since = std::chrono::duration<double>(now - last_print).count();
    if (opt.progress && writes && (since >= opt.progress_interval_s || sim.time() >= end)) {
      const double steps_per_s = (sim.steps() - steps_at_print) / std::max(since, 1e-9);
      const double sim_per_s = (sim.time() - sim_at_print) / std::max(since, 1e-9);
      std::fprintf(stderr, "\rt = %.4g / %.4g | N = %zu | %.1f steps/s | dt = %.2e | ETA %s   ",
                   sim.time(), end, sim.total_particles(), steps_per_s, sim.next_dt(),
                   hms((end - sim.time()) / std::max(sim_per_s, 1e-30)).c_str());
      if (sim.time() >= end) std::fprintf(stderr, "\n");
      last_print = now;
      steps_at_print = sim.steps();
      sim_at_print = sim.time();
    }
  }
  if (!out.stopped_by_signal && L.next_output < outputs.size()) {
    sim.gather_particles();
    for (; L.next_output < outputs.size(); ++L.next_output) {  // end = 0: the initial state only
      const std::string path = snapshot_path(out_dir, L.next_output);
      if (writes) write_snapshot(path, sim);
      out.snapshots.push_back(path);
    }
  }
  out.steps = sim.steps();
  out.clamps = sim.clamps();
  out.final_particles = sim.total_particles();
  if (const DecompositionCounts* c = sim.decomposition()) {
    // Summed over the processes, per exchange (one per force evaluation).
    const double per = 1.0 / static_cast<double>(std::max<std::uint64_t>(1, c->exchanges));
    const double calls = static_cast<double>(DomainDecomposition::collective_calls()) * per;  // before the sums below
    const double halo = static_cast<double>(DomainDecomposition::sum_all(c->halo_particles)) * per;
    const double bytes = static_cast<double>(DomainDecomposition::sum_all(c->bytes)) * per;
    const double msgs = static_cast<double>(DomainDecomposition::sum_all(c->messages)) * per;
    const double moved = static_cast<double>(DomainDecomposition::sum_all(c->migrated)) * per;
    const double worst = DomainDecomposition::max_all(c->imbalance);
    char line[512];
    char adaptive[120] = "";
    if (c->adaptive)
      std::snprintf(adaptive, sizeof adaptive, "adaptive h, each particle's own halo: %llu evaluations redone deeper; ",
                    static_cast<unsigned long long>(c->retries));
    if (c->shared)  // every process holds every particle: the results of each cut travel
      std::snprintf(line, sizeof line,
                    "%d processes sharing the force work: per force evaluation (%llu) %.1f particles' results "
                    "received, %.0f bytes in %.1f messages, %.1f collective calls; load imbalance %.1f%% (summed "
                    "over the evaluations)",
                    processes::size(), static_cast<unsigned long long>(c->exchanges), halo, bytes, msgs, calls,
                    100.0 * worst);
    else
      std::snprintf(line, sizeof line,
                    "%d processes: per force evaluation (%llu) %.1f halo particles, %.1f migrated, %.0f bytes in "
                    "%.1f messages, %.1f collective calls (with the output gathers); %llu rebalances; %sload "
                    "imbalance %.1f%% at the end",
                    processes::size(), static_cast<unsigned long long>(c->exchanges), halo, moved, bytes, msgs,
                    calls, static_cast<unsigned long long>(c->rebalances), adaptive, 100.0 * worst);
    out.decomposition = line;
  }
  out.wall_s = std::chrono::duration<double>(clock::now() - t0).count();
  return out;
}

}  // namespace sphdisc
