#pragma once
// Outputs of a run: HDF5 snapshots in the GADGET-4 layout (docs/conventions.md "Files"),
// the diagnostics time series (CSV), and the driver that runs a scene to its
// end writing both. Every file is written under a temporary name and renamed
// into place, so a final name never holds a partial file.
#include <csignal>
#include <functional>
#include <string>
#include <vector>

#include "sphdisc/checkpoint.hpp"
#include "sphdisc/files.hpp"  // write_file_atomically
#include "sphdisc/simulation.hpp"

namespace sphdisc {

void write_snapshot(const std::string& path, const Simulation& sim);

void write_diagnostics_csv(const std::string& path, const std::vector<DiagnosticsRow>& rows);

struct RunOptions {
  bool progress = true;           // progress line with ETA on stderr
  double progress_interval_s = 2.0;
  // Restart checkpoints (checkpoint.hpp); negative: the scene's [time]
  // checkpoint_wall_s / checkpoint_interval. They never change the run's
  // steps: a checkpoint is written after whichever step reaches the interval.
  double checkpoint_wall_s = -1;
  double checkpoint_interval = -1;
  int checkpoints_kept = 2;       // the newest ones; older are removed (>= 2 for a fallback)
  // Stored in every checkpoint. Empty text: the scene's file is read at start;
  // if it cannot be read, no checkpoints are written.
  SceneSource scene_source;
  const Checkpoint* resume = nullptr;  // continue from this checkpoint instead of t = 0
  // Set (to the signal number) by a signal handler: after the current step the
  // loop writes a checkpoint and returns with RunSummary::stopped_by_signal.
  const volatile std::sig_atomic_t* stop = nullptr;
  // One run over all processes of an MPI launch (Spread::kAllProcesses):
  // rank 0 writes every file, from particles gathered at each output.
  bool spread = false;
  // Called after every step, before the health check (a seam for tests).
  std::function<void(Simulation&)> after_step;
};

struct RunSummary {
  std::vector<std::string> snapshots;
  std::string diagnostics;
  std::size_t steps = 0;
  double wall_s = 0;
  std::size_t final_particles = 0;
  int stopped_by_signal = 0;      // non-zero: stopped early by this signal, after a checkpoint
  std::string last_checkpoint;    // the newest checkpoint written, if any
  ClampCounts clamps;             // the run's floor counts (describe_clamps)
  std::string decomposition;      // spread: processes, halo and balance figures (one line)
};

// Runs the scene from t = 0 (or from opt.resume) to its end, writing
// snapshot_NNN.h5 at the output times, diagnostics.csv and restart checkpoints
// into out_dir (created if needed). Refuses a scene whose memory estimate
// exceeds MemAvailable (InputError). A health failure (health.hpp) writes
// diagnostic_<step>.h5 beside the checkpoints, keeps them and throws HealthError.
RunSummary run_scene(const Scene& scene, const std::string& out_dir, const RunOptions& opt = {});

}  // namespace sphdisc
