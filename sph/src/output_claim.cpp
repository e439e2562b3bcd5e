#include "sphdisc/output_claim.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <thread>
#include <vector>

#include "sphdisc/error.hpp"
#include "sphdisc/internal/json_file.hpp"
#include "sphdisc/output.hpp"
#include "sphdisc/version.hpp"

namespace sphdisc {
namespace fs = std::filesystem;
using json = Json;  // keys in the order written

namespace {

std::string g_run_id;
std::string g_command_line;

constexpr const char* kLockName = ".sphdisc.lock";
constexpr const char* kManifestName = "run.json";
constexpr const char* kReplacedPrefix = ".replaced-";

std::string utc_iso(std::time_t t) {
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return b;
}
std::string now_iso() { return utc_iso(std::time(nullptr)); }

// "2026-12-16T14:35:12Z" as "2026-12-16 14:35:12 UTC", for messages.
std::string readable(const std::string& iso) {
  if (iso.size() == 20 && iso[10] == 'T' && iso[19] == 'Z') return iso.substr(0, 10) + " " + iso.substr(11, 8) + " UTC";
  return iso.empty() ? "an unknown time" : iso;
}

std::string host_name() {
  char b[256] = {0};
  if (::gethostname(b, sizeof b - 1) != 0) return "unknown-host";
  return b;
}

// Sortable by start time, unique across processes and hosts in practice.
std::string new_run_id() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%SZ", &tm);
  std::random_device rd;
  char id[64];
  std::snprintf(id, sizeof id, "%s-%d-%04x", stamp, static_cast<int>(::getpid()), rd() & 0xffffu);
  return id;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  if (in) ss << in.rdbuf();
  return ss.str();
}

std::string read_fd(int fd) {
  std::string text;
  char b[512];
  for (off_t at = 0;;) {
    const ssize_t n = ::pread(fd, b, sizeof b, at);
    if (n <= 0) break;
    text.append(b, static_cast<std::size_t>(n));
    at += n;
  }
  return text;
}

// The lock file's text: who holds (or last held) it, one "key=value" a line.
std::string holder_text(const std::string& command) {
  return "pid=" + std::to_string(::getpid()) + "\nhost=" + host_name() + "\ncommand=" + command +
         "\nstarted=" + now_iso() + "\n";
}
std::string holder_field(const std::string& text, const std::string& key) {
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (line.rfind(key + "=", 0) == 0) return line.substr(key.size() + 1);
  return "";
}
std::string describe_holder(const std::string& text) {
  const std::string pid = holder_field(text, "pid");
  if (pid.empty()) return "another sphdisc process";
  const std::string cmd = holder_field(text, "command");
  return "sphdisc " + (cmd.empty() ? std::string("process") : cmd) + " (pid " + pid + " on " +
         holder_field(text, "host") + ", since " + readable(holder_field(text, "started")) + ")";
}

// Takes the lock at lock_path (created if missing) or throws naming `what`
// and the process that holds it. LOCK_NB: a second writer is refused at once,
// never queued. ensure_dir re-creates the folder if a claim that gave up
// removed it meanwhile.
int take_lock(const std::string& lock_path, const std::string& what, const std::string& command, bool& created,
              const std::function<void()>& ensure_dir) {
  for (int attempt = 0; attempt < 50; ++attempt) {
    if (ensure_dir) ensure_dir();
    const bool existed = ::access(lock_path.c_str(), F_OK) == 0;
    const int fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) {
      const int err = errno;
      if (err == ENOENT && ensure_dir && attempt < 49) continue;
      throw IoError(what + ": cannot be written (lock file " + lock_path + ": " + std::strerror(err) + ")");
    }
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      if (err == EWOULDBLOCK) {
        // The holder writes its line just after taking the lock: give it a moment.
        std::string text = read_fd(fd);
        for (int i = 0; i < 20 && holder_field(text, "pid").empty(); ++i) {
          std::this_thread::sleep_for(std::chrono::milliseconds(10));
          text = read_fd(fd);
        }
        ::close(fd);
        throw IoError(what + ": in use by " + describe_holder(text) + "; wait for it to end or choose another --out");
      }
      ::close(fd);
      throw IoError(what + ": cannot lock " + lock_path + ": " + std::strerror(err));
    }
    // A claim that gave up removes its lock file: ours must be the file the
    // path names now, else two processes could each hold "the" lock.
    struct stat a {}, b {};
    if (::fstat(fd, &a) == 0 && ::stat(lock_path.c_str(), &b) == 0 && a.st_dev == b.st_dev && a.st_ino == b.st_ino) {
      created = !existed;
      const std::string text = holder_text(command);
      if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, text.data(), text.size(), 0) != static_cast<ssize_t>(text.size())) {
        ::close(fd);
        throw IoError(what + ": cannot be written (lock file " + lock_path + ": " + std::strerror(errno) + ")");
      }
      return fd;
    }
    ::close(fd);
  }
  throw IoError(what + ": cannot take the lock " + lock_path + " (it keeps being replaced)");
}

// A string field of a record, "" when missing or not a string (a hand-edited record).
std::string field(const json& m, const char* k) {
  return m.is_object() && m.contains(k) && m[k].is_string() ? m[k].get<std::string>() : std::string();
}

// "run ID (sphdisc simulate of SCENE, started T, finished T)" from a record.
std::string describe_run(const json& m) {
  auto str = [&](const char* k) { return field(m, k); };
  std::string d = "run " + (str("run_id").empty() ? std::string("(no id)") : str("run_id")) + " (sphdisc " +
                  (str("command").empty() ? std::string("?") : str("command"));
  if (!str("input").empty()) d += " of " + str("input");
  d += ", started " + readable(str("started"));
  if (str("status") == "finished") d += ", finished " + readable(str("finished"));
  else if (str("status") == "running")  // we hold the lock: its writer died without a word (kill -9, power)
    d += ", not finished: its process (pid " + (m.contains("pid") ? m["pid"].dump() : std::string("?")) + " on " +
         str("host") + ") ended without finishing";
  else d += ", not finished";
  return d + ")";
}

json new_record(const std::string& id, const ClaimRequest& r) {
  return json{{"run_id", id},
              {"command", r.command},
              {"input", r.input},
              {"command_line", g_command_line},
              {"status", "running"},
              {"started", now_iso()},
              {"finished", nullptr},
              {"host", host_name()},
              {"pid", static_cast<long>(::getpid())},
              {"version", kVersion},
              {"git_revision", kGitRevision}};
}

bool is_record_temporary(const std::string& name, const std::string& record) {
  return name.rfind(record + ".tmp.", 0) == 0;  // write_file_atomically's partial record of a killed claim
}

}  // namespace

struct OutputClaim::State {
  std::string target;  // the folder, or the file
  bool is_file = false;
  std::string lock_path, record_path;
  int fd = -1;
  json record;
  bool keep_record = true;   // kAmend: none
  bool made_dir = false;     // this claim created the folder
  bool made_lock = false;
  bool made_record = false;  // there was no record before this claim
  std::string aside;         // overwrite: where the replaced outputs wait for finish()
  bool finished = false;

  ~State() {
    if (fd >= 0) ::close(fd);  // releases the lock
  }
  void write_record() {
    // write_json_file replaces bytes that are not UTF-8: a path or argument
    // that is not UTF-8 must not make the record unwritable.
    write_json_file(record_path, record);
  }
};

OutputClaim::OutputClaim(std::unique_ptr<State> s) : s_(std::move(s)) { g_run_id = field(s_->record, "run_id"); }
OutputClaim::OutputClaim(OutputClaim&&) noexcept = default;

const std::string& OutputClaim::run_id() const {
  static const std::string none;
  return s_ ? g_run_id : none;
}

OutputClaim OutputClaim::folder(const std::string& dir, const ClaimRequest& r) {
  auto s = std::make_unique<State>();
  s->target = dir;
  s->lock_path = (fs::path(dir) / kLockName).string();
  s->record_path = (fs::path(dir) / kManifestName).string();
  s->keep_record = r.mode != ClaimMode::kAmend;
  std::error_code ec;
  std::function<void()> ensure_dir;
  if (r.mode == ClaimMode::kResume) {
    if (!fs::is_directory(dir, ec)) throw InputError(dir + ": --resume: not a directory");
  } else {
    if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
      throw IoError(dir + ": exists and is not a folder (expected an output folder for --out)");
    s->made_dir = !fs::exists(dir, ec);
    ensure_dir = [&dir] {
      std::error_code e;
      fs::create_directories(dir, e);
      if (e || !fs::is_directory(dir, e))
        throw IoError(dir + ": cannot create output directory" + (e ? ": " + e.message() : std::string()));
    };
  }
  s->fd = take_lock(s->lock_path, dir, r.command, s->made_lock, ensure_dir);
  if (!s->keep_record) return OutputClaim(std::move(s));

  // What is there already (we hold the lock: nobody changes it now).
  json old;
  const bool have_record = fs::exists(s->record_path, ec);
  if (have_record) {
    try {
      old = json::parse(read_text(s->record_path));
    } catch (const json::exception&) {
      old = json::object();
    }
    if (!old.is_object()) old = json::object();
  }
  std::vector<fs::path> entries;
  std::vector<fs::path> stale_records;  // partial records of killed runs: we hold the lock, nobody writes them
  std::string unrecorded;  // a file no run recorded
  std::size_t n_unrecorded = 0;
  for (fs::directory_iterator it(dir, ec), e; !ec && it != e; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (is_record_temporary(name, kManifestName)) stale_records.push_back(it->path());
    if (name == kLockName || is_record_temporary(name, kManifestName)) continue;
    entries.push_back(it->path());
    if (name != kManifestName && name.rfind(kReplacedPrefix, 0) != 0) {
      if (unrecorded.empty()) unrecorded = name;
      ++n_unrecorded;
    }
  }
  if (ec) throw IoError(dir + ": cannot list the output folder: " + ec.message());
  for (const auto& p : stale_records) fs::remove(p, ec);
  ec.clear();

  const bool resumable =
      r.command == "simulate" && field(old, "command") == "simulate" && field(old, "status") != "finished";
  if (r.mode == ClaimMode::kNew && have_record)
    throw IoError(dir + ": holds the outputs of " + describe_run(old) + "; pass --overwrite to replace them" +
                  (resumable ? ", --resume " + dir + " to continue that run," : "") + " or choose another --out");
  if ((r.mode == ClaimMode::kNew || r.mode == ClaimMode::kOverwrite) && !have_record && n_unrecorded > 0)
    throw IoError(dir + ": holds " + std::to_string(n_unrecorded) + " file(s) that no sphdisc run recorded (e.g. " +
                  unrecorded + ")" +
                  (r.mode == ClaimMode::kOverwrite ? "; --overwrite replaces only a run's outputs (run.json)" : "") +
                  "; choose an empty or new folder for --out");

  const std::string id = new_run_id();
  if (r.mode == ClaimMode::kResume && !field(old, "run_id").empty()) {
    s->record = old;  // the same run, continued
    s->record["status"] = "running";
    s->record["pid"] = static_cast<long>(::getpid());
    s->record["host"] = host_name();
    if (!s->record.contains("resumed") || !s->record["resumed"].is_array()) s->record["resumed"] = json::array();
    s->record["resumed"].push_back(now_iso());
  } else {
    s->record = new_record(id, r);
    s->made_record = !have_record;
  }
  if (r.mode == ClaimMode::kOverwrite && !entries.empty()) {
    // Moved aside now, deleted by finish(): the folder never shows the two
    // runs' files side by side, and a failed run leaves the old ones intact.
    s->aside = (fs::path(dir) / (kReplacedPrefix + id)).string();
    fs::create_directory(s->aside, ec);
    if (ec) throw IoError(dir + ": cannot move the replaced outputs aside (" + s->aside + "): " + ec.message());
    for (const auto& p : entries) {
      fs::rename(p, fs::path(s->aside) / p.filename(), ec);
      if (ec) throw IoError(p.string() + ": cannot move aside into " + s->aside + ": " + ec.message());
    }
  }
  s->write_record();
  return OutputClaim(std::move(s));
}

OutputClaim OutputClaim::file(const std::string& path, const ClaimRequest& r) {
  auto s = std::make_unique<State>();
  s->is_file = true;
  s->target = path;
  const fs::path p(path);
  const std::string name = p.filename().string();
  if (name.empty() || name == "." || name == "..") throw InputError(path + ": --out: expected a file name");
  std::error_code ec;
  if (fs::is_directory(p, ec)) throw InputError(path + ": --out: is a folder (expected an output file name)");
  const fs::path parent = p.parent_path().empty() ? fs::path(".") : p.parent_path();
  s->lock_path = (parent / ("." + name + ".lock")).string();
  s->record_path = (parent / ("." + name + ".run.json")).string();
  s->keep_record = r.mode != ClaimMode::kAmend;
  // Can we write there at all: found out now, not after the reconstruction.
  fs::create_directories(parent, ec);
  if (ec || !fs::is_directory(parent, ec))
    throw IoError(path + ": cannot be written (cannot create the folder " + parent.string() + ")");
  s->fd = take_lock(s->lock_path, path, r.command, s->made_lock, {});
  if (r.mode == ClaimMode::kNew && fs::exists(p, ec)) {
    std::string what;
    try {
      const json old = json::parse(read_text(s->record_path));
      if (old.is_object()) what = "written by " + describe_run(old);
    } catch (const json::exception&) {
    }
    if (what.empty()) {
      struct stat st {};
      what = (::stat(path.c_str(), &st) == 0 ? "last modified " + readable(utc_iso(st.st_mtime)) : std::string("")) +
             "; no record of the run that wrote it";
    }
    throw IoError(path + ": exists (" + what + "); pass --overwrite to replace it, or choose another --out");
  }
  // The record beside the file is written by finish(), once the file is
  // complete: until then the old one still describes the file there.
  s->record = new_record(new_run_id(), r);
  return OutputClaim(std::move(s));
}

void OutputClaim::finish() {
  if (!s_ || s_->finished) return;
  if (s_->keep_record) {
    s_->record["status"] = "finished";
    s_->record["finished"] = now_iso();
    s_->write_record();
  }
  s_->finished = true;
  if (!s_->is_file) {
    std::error_code ec;
    for (fs::directory_iterator it(s_->target, ec), e; !ec && it != e; it.increment(ec))
      if (it->path().filename().string().rfind(kReplacedPrefix, 0) == 0) {
        std::error_code rm;
        fs::remove_all(it->path(), rm);
      }
  }
}

OutputClaim::~OutputClaim() {
  if (!s_) return;
  g_run_id.clear();
  if (s_->finished || !s_->keep_record) {
    if (!s_->keep_record && s_->made_lock) ::unlink(s_->lock_path.c_str());
    return;
  }
  // Not finished: a stopped or failed run, or one refused later on (bad input).
  try {
    std::error_code ec;
    if (s_->is_file) {
      if (s_->made_lock && !fs::exists(s_->target, ec)) ::unlink(s_->lock_path.c_str());
      return;
    }
    bool outputs = false;
    for (fs::directory_iterator it(s_->target, ec), e; !ec && it != e && !outputs; it.increment(ec)) {
      const std::string name = it->path().filename().string();
      outputs = name != kLockName && name != kManifestName && !is_record_temporary(name, kManifestName) &&
                it->path().string() != s_->aside;
    }
    if (!outputs && !s_->aside.empty()) {
      // --overwrite, then a failure before any output (bad input): put the old run back.
      fs::remove(s_->record_path, ec);
      std::vector<fs::path> moved;
      for (fs::directory_iterator it(s_->aside, ec), e; !ec && it != e; it.increment(ec)) moved.push_back(it->path());
      for (const auto& p : moved) fs::rename(p, fs::path(s_->target) / p.filename(), ec);
      fs::remove(s_->aside, ec);  // only if empty
      return;
    }
    if (!outputs && s_->made_record) {
      // Nothing was written: leave the place as it was.
      fs::remove(s_->record_path, ec);
      if (s_->made_lock) ::unlink(s_->lock_path.c_str());
      if (s_->made_dir) fs::remove(s_->target, ec);  // only if empty
      return;
    }
    s_->record["status"] = "unfinished";
    s_->record["ended"] = now_iso();
    s_->write_record();
    if (!s_->aside.empty())
      std::fprintf(stderr, "sphdisc: warning: %s: the run did not finish; the outputs it was to replace are kept in %s\n",
                   s_->target.c_str(), s_->aside.c_str());
  } catch (...) {
    // A destructor reports nothing more; the lock is released all the same.
  }
}

const std::string& current_run_id() { return g_run_id; }

std::string csv_run_comment() { return g_run_id.empty() ? std::string() : "# sphdisc run " + g_run_id + "\n"; }

void set_command_line(int argc, const char* const* argv) {
  g_command_line.clear();
  for (int i = 0; i < argc; ++i) {
    if (i) g_command_line += ' ';
    g_command_line += argv[i];
  }
}

}  // namespace sphdisc
