#pragma once
// Restart checkpoints (docs/robustness.md). A checkpoint is one HDF5 file
// holding every particle field (the SPHDISC_PARTICLE_FIELDS list, so a field
// added there is checkpointed without touching this code), the Simulation's
// state, the run loop's state and the scene as given. A run resumed from it is
// bitwise identical to one that never stopped (same thread count), because
// nothing the next step reads is recomputed on resume.
//
// Files are checkpoint_<steps>.h5 in the output directory, written under a
// temporary name and renamed into place after an fsync, every dataset with the
// Fletcher32 checksum filter, which HDF5 verifies on every read.
#include <cstddef>
#include <string>
#include <vector>

#include "sphdisc/simulation.hpp"

namespace sphdisc {

// Where the run loop (run_scene) stands between two steps.
struct RunLoopState {
  std::size_t next_output = 0;        // index of the next snapshot_NNN.h5
  std::size_t diagnostics_count = 1;  // the next diagnostics row is due at count * interval
  double next_diagnostics = 0;
  std::size_t accreted_at_last = 0;   // accreted count at the last diagnostics row
  double t_last_diagnostics = 0;
  double next_checkpoint = 0;         // simulated time of the next interval checkpoint
  std::vector<DiagnosticsRow> rows;   // diagnostics.csv so far
};

// The scene exactly as the user gave it, so a resumed run parses the same Scene
// (and writes the same /Parameters into its snapshots).
struct SceneSource {
  std::string path;                    // as given on the command line (Scene::source)
  std::string text;                    // the file's contents
  std::vector<std::string> overrides;  // --set values, in order
};

struct Checkpoint {
  std::string path;
  SceneSource scene;
  SimulationState state;
  RunLoopState loop;
  Particles particles;
};

// "checkpoint_<steps, 12 digits>.h5": names sort in step order.
std::string checkpoint_file_name(std::size_t steps);

// Writes atomically; IoError naming the file on failure (the temporary file is
// removed, earlier checkpoints are untouched).
void write_checkpoint(const std::string& path, const Simulation& sim, const RunLoopState& loop,
                      const SceneSource& scene);

// Reads and verifies (Fletcher32, shapes, counts). InputError "FILE: WHERE: what".
Checkpoint read_checkpoint(const std::string& path);

// Checkpoint files in `dir`, newest (most steps) first.
std::vector<std::string> list_checkpoints(const std::string& dir);

// The newest checkpoint in `dir` that reads back intact. Each one passed over is
// appended to `passed_over` as a one-line reason. InputError if none is usable.
Checkpoint load_newest_checkpoint(const std::string& dir, std::vector<std::string>* passed_over);

// Rebuilds the scene stored in a checkpoint (parse_scene on the stored text).
Scene scene_of(const Checkpoint& c);

}  // namespace sphdisc
