#include "sphdisc/processes.hpp"

#include <cstdlib>
#include <initializer_list>

#ifdef SPHDISC_HAVE_MPI
#include <mpi.h>
#endif

namespace sphdisc::processes {

namespace {
// A process that no MPI launcher started runs alone: MPI_Init outside mpirun
// (a "singleton") costs about half a second of start-up per command, which
// every serial call of every subcommand would pay.
bool started_by_mpi_launcher() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE", "PMI_RANK"})
    if (std::getenv(name)) return true;
  return false;
}

int g_job_rank = 0;  // the launcher's
int g_job_size = 1;
int g_rank = 0;  // the run's: the job's, or 0 of 1 inside a RunAlone
int g_size = 1;
bool g_started = false;
}  // namespace

Session::Session(int& argc, char**& argv) {
#ifdef SPHDISC_HAVE_MPI
  if (!started_by_mpi_launcher()) return;
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  MPI_Comm_rank(MPI_COMM_WORLD, &g_job_rank);
  MPI_Comm_size(MPI_COMM_WORLD, &g_job_size);
  g_rank = g_job_rank;
  g_size = g_job_size;
  g_started = true;
#else
  (void)argc;
  (void)argv;
#endif
}

Session::~Session() {
#ifdef SPHDISC_HAVE_MPI
  if (g_started) MPI_Finalize();
  g_started = false;
#endif
}

int rank() { return g_rank; }
int size() { return g_size; }
bool is_root() { return g_rank == 0; }
int job_rank() { return g_job_rank; }
int job_size() { return g_job_size; }

RunAlone::RunAlone() : rank_(g_rank), size_(g_size) {
  g_rank = 0;
  g_size = 1;
}
RunAlone::~RunAlone() {
  g_rank = rank_;
  g_size = size_;
}

void abort_all(int exit_code) {
#ifdef SPHDISC_HAVE_MPI
  if (g_started && g_job_size > 1) MPI_Abort(MPI_COMM_WORLD, exit_code);
#endif
  std::exit(exit_code);
}

}  // namespace sphdisc::processes
