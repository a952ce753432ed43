// The run folder and the process's limits (run_folder.hpp).
#include "run_folder.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <fstream>
#include <limits>
#include <regex>
#include <string>

#include "lbdem/core/error.hpp"

namespace lbdem::scene::detail {

namespace fs = std::filesystem;

namespace {

/// The tables a run writes (the analysis' among them) besides its frames.
const std::vector<std::string>& table_names() {
  static const std::vector<std::string> t{"series.csv",       "run.pvd",      "aggregates.csv",
                                          "crossings.csv",    "profiles.csv", "pressure.csv",
                                          "fluid_profile.csv"};
  return t;
}

bool is_frame(const std::string& name) {
  static const std::regex frame(R"((fluid|particles)_[0-9]{6,}\.(vti|vtp))");
  return std::regex_match(name, frame);
}

bool pid_alive(long pid) {
  return pid > 0 && (::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM);
}

}  // namespace

bool holds_lbdem_run(const fs::path& dir) {
  std::ifstream in(dir / "run.json");
  std::string head(256, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  return head.find("\"lbdem_version\"") != std::string::npos;
}

bool is_run_output(const std::string& name) {
  return is_frame(name) || name == "run.json" || name == "deck.resolved.toml" ||
         std::find(table_names().begin(), table_names().end(), name) != table_names().end();
}

std::string checkpoint_name_problem(const std::string& name) {
  if (name.empty()) return "is empty: give a file name such as \"checkpoint.h5\"";
  if (name.find('/') != std::string::npos)
    return "is a path: give a plain file name (the checkpoint is written into the output "
           "folder, --out)";
  if (name == "." || name == "..") return "is not a file name";
  if (name.size() > 240)  // NAME_MAX is 255 on Linux file systems, and ".tmp" is appended
    return "is longer than 240 bytes: the checkpoint could not be written at the end";
  for (const char c : name)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      return "holds a control character: give a plain file name";
  if (name.size() < 4 || name.compare(name.size() - 3, 3, ".h5") != 0 || name[0] == '.')
    return "must be a file name ending in \".h5\" (and not starting with \".\")";
  if (is_run_output(name)) return "is a file the run writes itself: choose another name";
  return {};
}

FolderLock::FolderLock(const fs::path& dir) {
  const fs::path path = dir / ".lbdem.lock";
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) return;  // a folder we cannot lock is written unguarded (as before), not refused
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    std::string other;
    if (std::ifstream in(path); in) std::getline(in, other);
    ::close(fd);
    throw RefusedError("another lbdem run is writing to '" + dir.string() + "'" +
                       (other.empty() ? std::string() : " (pid " + other + ")") +
                       ": give this run another --out folder, or wait for that one to end");
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd, 0) == 0) {
    [[maybe_unused]] const ssize_t n = ::write(fd, pid.data(), pid.size());  // for the message
  }
  fd_ = fd;
}

FolderLock::~FolderLock() {
  if (fd_ >= 0) ::close(fd_);  // closing the descriptor releases the lock
}

std::vector<std::string> remove_stale_temporaries(const fs::path& dir) {
  static const std::regex tmp(R"(\..+\.tmp\.([0-9]+))");
  std::vector<std::string> removed;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    std::smatch m;
    bool stale = false;
    if (std::regex_match(name, m, tmp))
      stale = m[1].length() < 10 && !pid_alive(std::stol(m[1].str())) &&
              std::stol(m[1].str()) != ::getpid();
    else if (name.size() > 7 && name.compare(name.size() - 7, 7, ".h5.tmp") == 0)
      stale = true;  // a checkpoint write that did not finish; the next write removes it too
    if (!stale || !e.is_regular_file(ec)) continue;
    if (fs::remove(e.path(), ec)) removed.push_back(name);
  }
  std::sort(removed.begin(), removed.end());
  return removed;
}

std::vector<std::string> remove_other_outputs(const fs::path& dir,
                                              const std::vector<std::string>& keep) {
  std::vector<std::string> removed;
  std::error_code ec;

  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (!is_frame(name) &&
        std::find(table_names().begin(), table_names().end(), name) == table_names().end())
      continue;
    if (std::find(keep.begin(), keep.end(), name) != keep.end() || !e.is_regular_file(ec)) continue;
    if (fs::remove(e.path(), ec)) removed.push_back(name);
  }
  std::sort(removed.begin(), removed.end());
  return removed;
}

double memory_limit(std::string* what) {
  double best = 0;
  auto take = [&](double v, const char* name) {
    if (v > 0 && (best == 0 || v < best)) {
      best = v;
      if (what) *what = name;
    }
  };
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
  if (pages > 0 && page > 0) take(double(pages) * double(page), "physical memory");
  for (const char* f :
       {"/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"}) {
    std::ifstream in(f);
    std::string v;
    if (in >> v && v != "max") {
      try {
        const double b = std::stod(v);
        if (b < 1e18) take(b, "the cgroup memory limit");
      } catch (...) {
      }
    }
  }
  for (const auto& [res, name] :
       {std::pair{RLIMIT_AS, "ulimit -v"}, std::pair{RLIMIT_DATA, "ulimit -d"}}) {
    rlimit rl{};
    if (::getrlimit(res, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY) take(double(rl.rlim_cur), name);
  }
  return best;
}

}  // namespace lbdem::scene::detail
