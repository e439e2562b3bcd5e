#pragma once
// Outputs of a run: HDF5 snapshots in the GADGET-4 layout (design.md "Files"),
// the diagnostics time series (CSV), and the driver that runs a scene to its
// end writing both. Every file is written under a temporary name and renamed
// into place, so a final name never holds a partial file.
#include <string>
#include <vector>

#include "sphdisc/simulation.hpp"

namespace sphdisc {

void write_snapshot(const std::string& path, const Simulation& sim);

void write_diagnostics_csv(const std::string& path, const std::vector<DiagnosticsRow>& rows);

struct RunOptions {
  bool progress = true;           // progress line with ETA on stderr
  double progress_interval_s = 2.0;
};

struct RunSummary {
  std::vector<std::string> snapshots;
  std::string diagnostics;
  std::size_t steps = 0;
  double wall_s = 0;
  std::size_t final_particles = 0;
};

// Runs the scene from t = 0 to its end, writing snapshot_NNN.h5 at the output
// times and diagnostics.csv into out_dir (created if needed).
RunSummary run_scene(const Scene& scene, const std::string& out_dir, const RunOptions& opt = {});

// Writes `text` to `path` atomically (temporary name in the same directory,
// then rename). Throws IoError naming the file on failure.
void write_file_atomically(const std::string& path, const std::string& text);

}  // namespace sphdisc
