#pragma once
// The indices i in [0, n) with keep(i), in ascending order, found by all
// threads: each counts its static share, the shares are offset by a prefix
// sum, and each writes its own. No serial pass over n (no serial
// section that grows with N), and the result does not depend on the thread
// count. A run on one thread is one pass (team.hpp).
#include <omp.h>

#include <cstddef>
#include <vector>

#include "team.hpp"

namespace sphdisc {

template <class Keep>
void parallel_filter(std::size_t n, Keep&& keep, std::vector<std::size_t>& out) {
  if (!team_runs(n)) {
    out.clear();
    for (std::size_t i = 0; i < n; ++i)
      if (keep(i)) out.push_back(i);
    return;
  }
  std::vector<std::size_t> offset(static_cast<std::size_t>(omp_get_max_threads()) + 1, 0);
  if (team_held()) {  // the same shares, as two loops of the held team (team.hpp)
    const std::size_t T = offset.size() - 1;
    team_for(T, [&](std::size_t t) {
      std::size_t count = 0;
      for (std::size_t i = n * t / T; i < n * (t + 1) / T; ++i) count += keep(i) ? 1 : 0;
      offset[t + 1] = count;
    }, 1);
    for (std::size_t k = 0; k < T; ++k) offset[k + 1] += offset[k];
    out.resize(offset[T]);
    team_for(T, [&](std::size_t t) {
      std::size_t w = offset[t];
      for (std::size_t i = n * t / T; i < n * (t + 1) / T; ++i)
        if (keep(i)) out[w++] = i;
    }, 1);
    return;
  }
#pragma omp parallel
  {
    const std::size_t T = static_cast<std::size_t>(omp_get_num_threads());
    const std::size_t t = static_cast<std::size_t>(omp_get_thread_num());
    const std::size_t lo = n * t / T, hi = n * (t + 1) / T;
    std::size_t count = 0;
    for (std::size_t i = lo; i < hi; ++i) count += keep(i) ? 1 : 0;
    offset[t + 1] = count;
#pragma omp barrier
#pragma omp single
    {
      for (std::size_t k = 0; k < T; ++k) offset[k + 1] += offset[k];
      out.resize(offset[T]);
    }
    std::size_t w = offset[t];
    for (std::size_t i = lo; i < hi; ++i)
      if (keep(i)) out[w++] = i;
  }
}

}  // namespace sphdisc
