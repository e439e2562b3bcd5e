#pragma once
// Where a command writes: one process at a time, and never over another run's
// results unless asked (docs/robustness.md "Output folders").
//
// A claim on an output folder takes DIR/.sphdisc.lock with flock(2) (the kernel
// drops it when the holder dies, so a lock left by kill -9 is free again; the
// file keeps the holder's pid, host and start for the refusal) and records the
// run in DIR/run.json (run id, command, input, start and finish times, version).
// A claim on a single output file does the same with .NAME.lock and
// .NAME.run.json beside it. Every command that writes takes one, at the start:
//
//   auto claim = sphdisc::OutputClaim::folder(out, {"observe", snapshot, mode});
//   ... write into out ...
//   claim.finish();
//
// Refusals are IoError (exit 3), one line, before any long work.
#include <memory>
#include <string>

namespace sphdisc {

enum class ClaimMode {
  kNew,        // the folder must be new or empty; the file must not exist
  kOverwrite,  // --overwrite: replace another run's outputs as a whole
  kResume,     // --resume: continue the run recorded there (it keeps its run id)
  kAmend,      // re-draw a product in place (tradeoff --replot): the lock only, no record
};

inline ClaimMode new_or_overwrite(bool overwrite) { return overwrite ? ClaimMode::kOverwrite : ClaimMode::kNew; }

struct ClaimRequest {
  std::string command;  // the subcommand, e.g. "simulate"
  std::string input;    // what it reads (scene, snapshot, spectra): recorded and named in refusals
  ClaimMode mode = ClaimMode::kNew;
};

class OutputClaim {
 public:
  // Folder outputs. kNew: DIR missing (created), empty, or holding only an
  // earlier claim's lock; a folder holding a recorded run or files no run
  // recorded is refused. kOverwrite: a recorded run's outputs are moved aside
  // into DIR/.replaced-<run id> at once and deleted by finish(); the new run
  // writes into DIR itself, so its paths (and --resume DIR) stay true.
  // kResume: DIR must exist; the recorded run continues under its own id.
  static OutputClaim folder(const std::string& dir, const ClaimRequest& request);
  // A single output file (tomogram --out MAP.fits): parent folders created,
  // an existing file refused unless kOverwrite (its writer replaces it by
  // rename, atomically).
  static OutputClaim file(const std::string& path, const ClaimRequest& request);

  OutputClaim(OutputClaim&&) noexcept;
  // Releases the lock. Without finish(): the record says "unfinished" (a
  // stopped or failed run; simulate --resume continues it), and a claim that
  // made a folder or record which received no output removes them again.
  ~OutputClaim();

  const std::string& run_id() const;
  // The command finished: the record says so; replaced outputs are deleted.
  void finish();

  struct State;

 private:
  explicit OutputClaim(std::unique_ptr<State> s);
  std::unique_ptr<State> s_;
};

// The run id of the claim this process holds, "" when none: CSV writers put
// it in a leading "# " line (csv_run_comment), FITS writers in a RUNID
// keyword, snapshots in /Parameters/run_id.
const std::string& current_run_id();
std::string csv_run_comment();

// The command line recorded in run.json (main() sets it).
void set_command_line(int argc, const char* const* argv);

}  // namespace sphdisc
