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

// Ends every process of the run at once with this exit code (MPI_Abort), so that
// an error on one process never leaves the others waiting in a collective.
[[noreturn]] void abort_all(int exit_code);

}  // namespace sphdisc::processes
