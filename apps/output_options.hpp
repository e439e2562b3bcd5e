#pragma once
// The --overwrite flag of every command that writes (sphdisc/output_claim.hpp
// does the locking and the refusing).
#include <CLI/CLI.hpp>

#include "sphdisc/output_claim.hpp"

namespace sphdisc::app {

inline void add_overwrite_flag(CLI::App& sub, bool& overwrite) {
  sub.add_flag("--overwrite", overwrite,
               "replace the outputs of an earlier run at --out (refused without it; docs/robustness.md)");
}

}  // namespace sphdisc::app
