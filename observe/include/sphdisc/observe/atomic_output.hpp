#pragma once
// The atomic writer of observe's products is sph's (files.hpp); this name stays
// for the callers that still spell it so.
#include "sphdisc/files.hpp"

namespace sphdisc::observe {

using AtomicOutput = sphdisc::AtomicFile;

}  // namespace sphdisc::observe
