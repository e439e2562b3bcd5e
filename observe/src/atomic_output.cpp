#include "sphdisc/observe/atomic_output.hpp"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>

#include "sphdisc/error.hpp"

namespace sphdisc::observe {

AtomicOutput::AtomicOutput(std::string final_path) : final_(std::move(final_path)) {
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path p(final_);
  // Same directory, so rename() is atomic (no cross-device copy); a leading
  // dot keeps the partial file out of globs of finished products.
  temp_ = (p.parent_path() / ("." + p.filename().string() + ".tmp" + std::to_string(getpid()) +
                              "-" + std::to_string(counter++)))
              .string();
  std::remove(temp_.c_str());
}

AtomicOutput::~AtomicOutput() {
  if (!committed_) std::remove(temp_.c_str());
}

void AtomicOutput::commit() {
  if (std::rename(temp_.c_str(), final_.c_str()) != 0)
    throw IoError(final_ + ": cannot be written (rename from temporary file failed)");
  committed_ = true;
}

}  // namespace sphdisc::observe
