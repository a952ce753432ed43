// Atomic file output: write to `.<name>.tmp.<pid>` in the target folder, fsync, rename.
// rename(2) within one file system replaces the target in one step, so a reader (or a run
// that crashes half-way through a write) sees either the old file or the complete new one.
#include "lbdem/io/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>
#include <system_error>

namespace lbdem::io {
namespace {

namespace fs = std::filesystem;

fs::path temp_path_for(const fs::path& path) {
  const std::string name = ".";
  return path.parent_path() /
         (name + path.filename().string() + ".tmp." + std::to_string(::getpid()));
}

[[noreturn]] void fail(const fs::path& path, const std::string& what, int err) {
  throw std::runtime_error("cannot write '" + path.string() + "': " + what + ": " +
                           std::strerror(err));
}

void remove_quietly(const fs::path& p) {
  std::error_code ec;
  fs::remove(p, ec);
}

/// fsync an existing file by path (used after a library such as VTK closed it).
void fsync_path(const fs::path& tmp, const fs::path& target) {
  const int fd = ::open(tmp.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) fail(target, "cannot reopen temporary file '" + tmp.string() + "'", errno);
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    fail(target, "fsync of '" + tmp.string() + "' failed", err);
  }
  ::close(fd);
}

/// Make the rename durable: fsync the folder (best effort; some file systems refuse).
void fsync_folder(const fs::path& folder) {
  const int fd = ::open(folder.empty() ? "." : folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0) {
    (void)::fsync(fd);
    ::close(fd);
  }
}

void rename_into_place(const fs::path& tmp, const fs::path& path) {
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    remove_quietly(tmp);
    throw std::runtime_error("cannot write '" + path.string() + "': rename from '" + tmp.string() +
                             "' failed: " + ec.message());
  }
  fsync_folder(path.parent_path());
}

}  // namespace

void write_atomically(const fs::path& path, std::string_view content) {
  const fs::path tmp = temp_path_for(path);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail(path, "cannot create temporary file '" + tmp.string() + "'", errno);
  const char* p = content.data();
  std::size_t left = content.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      remove_quietly(tmp);
      fail(path, "write failed", err);
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    remove_quietly(tmp);
    fail(path, "fsync failed", err);
  }
  if (::close(fd) != 0) {
    const int err = errno;
    remove_quietly(tmp);
    fail(path, "close failed", err);
  }
  rename_into_place(tmp, path);
}

void write_atomically(const fs::path& path,
                      const std::function<void(const fs::path& tmp)>& writer) {
  const fs::path tmp = temp_path_for(path);
  try {
    writer(tmp);
    if (!fs::exists(tmp)) {
      throw std::runtime_error("cannot write '" + path.string() +
                               "': the writer produced no file at '" + tmp.string() + "'");
    }
    fsync_path(tmp, path);
  } catch (...) {
    remove_quietly(tmp);
    throw;
  }
  rename_into_place(tmp, path);
}

}  // namespace lbdem::io
