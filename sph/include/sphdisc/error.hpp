#pragma once
// Errors that reach the user as one line and a documented exit code
// (docs/exit-codes.md). Library code throws; only apps print and exit.
#include <stdexcept>
#include <string>

namespace sphdisc {

enum class ExitCode : int {
  kOk = 0,
  kRuntime = 1,     // a failure inside a run (numerical health, internal)
  kBadInput = 2,    // a scene, snapshot, FITS, ASCII file or argument is wrong
  kIo = 3,          // a file cannot be written (disk full, unwritable directory)
};

class Error : public std::runtime_error {
 public:
  Error(ExitCode code, const std::string& what) : std::runtime_error(what), code_(code) {}
  ExitCode code() const { return code_; }

 private:
  ExitCode code_;
};

// Bad input: the message names the file, the key/HDU/line and what was expected.
struct InputError : Error {
  explicit InputError(const std::string& what) : Error(ExitCode::kBadInput, what) {}
};
struct IoError : Error {
  explicit IoError(const std::string& what) : Error(ExitCode::kIo, what) {}
};
struct RuntimeError : Error {
  explicit RuntimeError(const std::string& what) : Error(ExitCode::kRuntime, what) {}
};

}  // namespace sphdisc
