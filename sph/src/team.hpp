#pragma once
// Whether a loop over n items opens an OpenMP parallel region. A region costs
// a futex system call at its join barrier even for a team of one (libgomp
// wakes the barrier's waiters unconditionally): about 1.5 us here, more than
// a loop over a few particles costs. A loop the calling thread's team would
// run on one thread (omp_get_max_threads() == 1: OMP_NUM_THREADS=1, or a
// small block substep) or shorter than `from` runs inline instead; the
// iterations and their order are those of one thread either way.
#include <omp.h>

#include <cstddef>

namespace sphdisc {

inline bool team_runs(std::size_t n, std::size_t from = 2) { return n >= from && omp_get_max_threads() > 1; }

// f(k) for k in [0, n): inline where team_runs says so, else one parallel
// loop, split statically (chunk == 0) or handed out in chunks of `chunk`
// (passes whose per-item cost varies, as a particle's neighbour count does).
// No result may depend on which thread runs k.
template <class F>
void team_for(std::size_t n, F&& f, std::size_t chunk = 0, std::size_t from = 2) {
  if (!team_runs(n, from)) {
    for (std::size_t k = 0; k < n; ++k) f(k);
  } else if (chunk == 0) {
#pragma omp parallel for schedule(static)
    for (std::size_t k = 0; k < n; ++k) f(k);
  } else {
#pragma omp parallel for schedule(dynamic, chunk)
    for (std::size_t k = 0; k < n; ++k) f(k);
  }
}

}  // namespace sphdisc
