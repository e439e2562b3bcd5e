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

}  // namespace sphdisc
