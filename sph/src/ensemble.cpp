#include "sphdisc/ensemble.hpp"

#include <chrono>
#include <cstring>
#include <deque>
#include <map>
#include <thread>

#include "sphdisc/error.hpp"
#include "sphdisc/processes.hpp"

#ifdef SPHDISC_HAVE_MPI
#include <mpi.h>
#endif

namespace sphdisc::ensemble {

namespace {
bool spread() { return processes::job_size() > 1; }

#ifdef SPHDISC_HAVE_MPI
constexpr int kGatherTag = 7316;

// MPI_Wait spins on its core; this sleeps between tests, from 50 us up to
// 10 ms, which bounds the added latency at 10 ms per wait.
void wait_politely(MPI_Request& r) {
  auto nap = std::chrono::microseconds(50);
  for (;;) {
    int done = 0;
    MPI_Test(&r, &done, MPI_STATUS_IGNORE);
    if (done) return;
    std::this_thread::sleep_for(nap);
    nap = std::min(nap * 2, std::chrono::microseconds(10000));
  }
}
#endif
}  // namespace

int owner(std::size_t item) { return static_cast<int>(item % static_cast<std::size_t>(processes::job_size())); }
bool owns(std::size_t item) { return owner(item) == processes::job_rank(); }

std::string broadcast(const std::string& bytes) {
  if (!spread()) return bytes;
#ifdef SPHDISC_HAVE_MPI
  unsigned long long n = bytes.size();
  MPI_Request r;
  MPI_Ibcast(&n, 1, MPI_UNSIGNED_LONG_LONG, 0, MPI_COMM_WORLD, &r);
  wait_politely(r);
  std::string out = processes::job_rank() == 0 ? bytes : std::string(n, '\0');
  if (n > 0) {
    MPI_Ibcast(out.data(), static_cast<int>(n), MPI_BYTE, 0, MPI_COMM_WORLD, &r);
    wait_politely(r);
  }
  return out;
#else
  return bytes;
#endif
}

int share_exit_code(int code) {
  if (!spread()) return code;
  Record rec;
  rec.put(static_cast<std::uint64_t>(code));
  const std::string b = broadcast(rec.bytes());
  return static_cast<int>(Reader(b).u64());
}

void agree(const std::function<void()>& step) {
  if (!spread()) {
    step();  // one process: its own exception, as without an ensemble
    return;
  }
  int code = 0;
  std::string line;
  try {
    step();
  } catch (const Error& e) {
    code = static_cast<int>(e.code());
    line = std::string("sphdisc: error: ") + e.what();
  } catch (const std::exception& e) {
    code = static_cast<int>(ExitCode::kRuntime);
    line = std::string("sphdisc: internal error: ") + e.what();
  }
#ifdef SPHDISC_HAVE_MPI
  // The lowest rank that failed, then its exit code.
  const int me = processes::job_rank();
  int mine = code != 0 ? me : processes::job_size(), first = 0;
  MPI_Request r;
  MPI_Iallreduce(&mine, &first, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD, &r);
  wait_politely(r);
  if (first == processes::job_size()) return;
  int shared = code;
  MPI_Ibcast(&shared, 1, MPI_INT, first, MPI_COMM_WORLD, &r);
  wait_politely(r);
  throw Agreed(shared, me == first ? line : std::string(), me == first);
#endif
}

Record& Record::put(double v) {
  bytes_.append(reinterpret_cast<const char*>(&v), sizeof v);
  return *this;
}
Record& Record::put(std::uint64_t v) {
  bytes_.append(reinterpret_cast<const char*>(&v), sizeof v);
  return *this;
}
Record& Record::put(const std::string& v) {
  put(static_cast<std::uint64_t>(v.size()));
  bytes_.append(v);
  return *this;
}
Record& Record::put(const std::vector<double>& v) {
  put(static_cast<std::uint64_t>(v.size()));
  bytes_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(double));
  return *this;
}

void Reader::take(void* out, std::size_t n) {
  if (at_ + n > bytes_.size()) throw RuntimeError("ensemble: a result record ended early (a process sent less than its reader expects)");
  std::memcpy(out, bytes_.data() + at_, n);
  at_ += n;
}
double Reader::f64() {
  double v;
  take(&v, sizeof v);
  return v;
}
std::uint64_t Reader::u64() {
  std::uint64_t v;
  take(&v, sizeof v);
  return v;
}
std::string Reader::str() {
  std::string v(u64(), '\0');
  take(v.data(), v.size());
  return v;
}
std::vector<double> Reader::f64s() {
  std::vector<double> v(u64());
  take(v.data(), v.size() * sizeof(double));
  return v;
}

struct Gather::State {
  std::size_t n = 0;
  std::map<std::size_t, std::string> results;  // on the root
#ifdef SPHDISC_HAVE_MPI
  // Messages in flight: item index then bytes. Their buffers must outlive
  // the sends, so a Gather destroyed before finish() (an error unwinding,
  // which ends the job) leaks them rather than free memory MPI may still read.
  std::deque<std::string>* buffers = new std::deque<std::string>;
  std::vector<MPI_Request> sends;
#endif
};

Gather::Gather(std::size_t n) : s_(std::make_unique<State>()) { s_->n = n; }

Gather::~Gather() {
#ifdef SPHDISC_HAVE_MPI
  if (s_->sends.empty()) delete s_->buffers;
#endif
}

void Gather::put(std::size_t item, std::string bytes) {
  if (processes::job_rank() == 0 || !spread()) {
    s_->results[item] = std::move(bytes);
    return;
  }
#ifdef SPHDISC_HAVE_MPI
  Record head;
  head.put(static_cast<std::uint64_t>(item));
  s_->buffers->push_back(head.bytes() + bytes);
  const std::string& b = s_->buffers->back();
  MPI_Request r;
  MPI_Isend(b.data(), static_cast<int>(b.size()), MPI_BYTE, 0, kGatherTag, MPI_COMM_WORLD, &r);
  s_->sends.push_back(r);
#endif
}

void Gather::poll() {
#ifdef SPHDISC_HAVE_MPI
  if (!spread() || processes::job_rank() != 0) return;
  for (;;) {
    int flag = 0;
    MPI_Status st;
    MPI_Iprobe(MPI_ANY_SOURCE, kGatherTag, MPI_COMM_WORLD, &flag, &st);
    if (!flag) return;
    int count = 0;
    MPI_Get_count(&st, MPI_BYTE, &count);
    std::string b(static_cast<std::size_t>(count), '\0');
    MPI_Recv(b.data(), count, MPI_BYTE, st.MPI_SOURCE, kGatherTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    const std::size_t item = Reader(b).u64();
    s_->results[item] = b.substr(sizeof(std::uint64_t));
  }
#endif
}

bool Gather::has(std::size_t item) const { return s_->results.count(item) > 0; }

const std::string& Gather::get(std::size_t item) const {
  const auto it = s_->results.find(item);
  if (it == s_->results.end()) throw RuntimeError("ensemble: result " + std::to_string(item) + " has not arrived");
  return it->second;
}

void Gather::finish() {
#ifdef SPHDISC_HAVE_MPI
  if (!spread()) return;
  if (processes::job_rank() == 0) {
    auto nap = std::chrono::microseconds(50);
    while (s_->results.size() < s_->n) {
      const std::size_t before = s_->results.size();
      poll();
      if (s_->results.size() == before) {
        std::this_thread::sleep_for(nap);
        nap = std::min(nap * 2, std::chrono::microseconds(10000));
      }
    }
    return;
  }
  for (auto& r : s_->sends) wait_politely(r);
  s_->sends.clear();
#endif
}

}  // namespace sphdisc::ensemble
