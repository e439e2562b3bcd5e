#pragma once
// The processes of one run. Built with MPI (CMake found it: SPHDISC_HAVE_MPI),
// a run started by mpirun has several; otherwise, and always without MPI, a run
// is one process of rank 0 and every call here is a no-op.
namespace sphdisc::processes {

// Started once, by the executable's main, before anything else; ends MPI when it
// goes out of scope. OpenMP threads run inside each process, and only the main
// thread calls MPI (MPI_THREAD_FUNNELED).
class Session {
 public:
  Session(int& argc, char**& argv);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
};

int rank();   // 0 .. size() - 1
int size();   // 1 without MPI or outside mpirun
bool is_root();

// The whole job's processes (mpirun -np N), whatever RunAlone is open: the
// ensemble (ensemble.hpp) hands independent runs out over these.
int job_rank();
int job_size();

// Within its scope the calling process makes a run of its own, whatever the
// launcher started: rank() is 0 and size() 1, so that code which spreads a run
// over the processes it asks size() for keeps it on this one. The ensemble
// opens one around each independent run it hands to a process.
class RunAlone {
 public:
  RunAlone();
  ~RunAlone();
  RunAlone(const RunAlone&) = delete;
  RunAlone& operator=(const RunAlone&) = delete;

 private:
  int rank_, size_;
};

// Ends every process of the run at once with this exit code (MPI_Abort), so that
// an error on one process never leaves the others waiting in a collective.
[[noreturn]] void abort_all(int exit_code);

}  // namespace sphdisc::processes
