#pragma once
// An ensemble: independent one-process runs handed out over the job's
// processes (processes::job_size(); one without MPI or mpirun, where every
// call here is local and costs nothing). Item k belongs to process
// k mod job_size(); its owner runs it inside a processes::RunAlone and puts its
// result, a Record's bytes, into a Gather, which collects them on the job's
// root (rank 0) in item order. Processes that wait (for the root's exit code,
// a broadcast, the last results) sleep between polls instead of spinning as
// MPI's blocking calls do, so that a waiting process leaves its core to the
// ones still working (on a 2-core machine with -np 2, half the machine).
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace sphdisc::ensemble {

int owner(std::size_t item);  // item mod processes::job_size()
bool owns(std::size_t item);  // owner(item) == processes::job_rank()

// Every process returns the root's `code` (the others' argument is ignored):
// how the processes that wait during a root-only command end with its exit code.
int share_exit_code(int code);

// `bytes` of the root, on every process (the others' argument is ignored).
std::string broadcast(const std::string& bytes);

// What agree() throws where a step failed on some process: on the first
// process (lowest rank) whose step threw, `report` is true and `line` is the
// one line to print ("sphdisc: error: ..."); elsewhere `report` is false and
// the process ends silently with the same exit code.
class Agreed : public std::exception {
 public:
  Agreed(int code, std::string line, bool report) : code_(code), line_(std::move(line)), report_(report) {}
  int code() const { return code_; }
  const std::string& line() const { return line_; }
  bool report() const { return report_; }
  const char* what() const noexcept override { return line_.c_str(); }

 private:
  int code_;
  std::string line_;
  bool report_;
};

// Runs `step` on every process of the job and lets them agree on its outcome:
// a collective, called by every process at the same point. If the step threw
// anywhere, every process throws Agreed (see above), so that a bad input found
// by all of them (they all read the same scene) is reported once, and one
// found by the root alone (its output folder is taken) stops the others too.
// In a job of one process the step's own exception leaves it unchanged.
void agree(const std::function<void()>& step);

// A flat record of numbers, strings and arrays: one item's result, read back
// in the order it was written. Doubles travel as their bytes, bit for bit.
class Record {
 public:
  Record& put(double v);
  Record& put(std::uint64_t v);
  Record& put(const std::string& v);
  Record& put(const std::vector<double>& v);
  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
};

class Reader {
 public:
  explicit Reader(const std::string& bytes) : bytes_(bytes) {}
  double f64();
  std::uint64_t u64();
  std::string str();
  std::vector<double> f64s();

 private:
  void take(void* out, std::size_t n);
  const std::string& bytes_;
  std::size_t at_ = 0;
};

// The results of an ensemble of `n` items, gathered on the root. One Gather at
// a time per job (its messages share one tag).
class Gather {
 public:
  explicit Gather(std::size_t n);
  ~Gather();
  Gather(const Gather&) = delete;
  Gather& operator=(const Gather&) = delete;

  // On the item's owner: its result, kept on the root and sent there from any
  // other process (the call does not wait for the root to take it).
  void put(std::size_t item, std::string bytes);
  // On the root: takes whatever has arrived, never waits.
  void poll();
  bool has(std::size_t item) const;
  const std::string& get(std::size_t item) const;
  // On the root: waits for every item; elsewhere: until this process's
  // results have been delivered.
  void finish();

  struct State;

 private:
  std::unique_ptr<State> s_;
};

}  // namespace sphdisc::ensemble
