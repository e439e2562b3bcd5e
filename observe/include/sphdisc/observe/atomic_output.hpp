#pragma once
// Atomic output: a product is written under a temporary name in the same
// directory and renamed onto its final name only when complete, so a final name
// never holds a partial file (a crash or an error leaves nothing, or the old file).
#include <string>

namespace sphdisc::observe {

class AtomicOutput {
 public:
  explicit AtomicOutput(std::string final_path);
  ~AtomicOutput();  // removes the temporary file unless commit() succeeded
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;

  const std::string& temp_path() const { return temp_; }
  const std::string& final_path() const { return final_; }
  void commit();  // rename(temp, final); throws IoError

 private:
  std::string final_, temp_;
  bool committed_ = false;
};

}  // namespace sphdisc::observe
