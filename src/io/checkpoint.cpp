// HDF5 checkpoints (include/lbdem/io/checkpoint.hpp), with the HDF5 C API. Every entry of the
// State is one 1D dataset at its name (intermediate groups created on the way); its element
// type says which vector it was (f64, i64, u64, i32, u8, variable-length string), and a
// "checksum" attribute over its bytes catches a corrupt file. HDF5 itself refuses a truncated
// file at open (the superblock records the end-of-file address).
#include "lbdem/io/checkpoint.hpp"

#include <fcntl.h>
#include <hdf5.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <system_error>
#include <vector>

namespace lbdem::io {
namespace {

namespace fs = std::filesystem;

/// Closes an HDF5 identifier at the end of its scope.
class Id {
 public:
  Id(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Id() {
    if (id_ >= 0) close_(id_);
  }
  Id(Id&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  Id& operator=(Id&&) = delete;
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }
  /// Close now and report whether the close succeeded (flush errors surface here).
  bool close() {
    const herr_t r = id_ >= 0 ? close_(id_) : 0;
    id_ = -1;
    return r >= 0;
  }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

/// HDF5 prints its error stack to stderr by default; we turn it into our own messages.
void quiet_hdf5() {
  static const bool done = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)done;
}

/// The innermost HDF5 error message (e.g. "truncated file: eof = …"), or "".
std::string hdf5_reason() {
  std::string msg;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_UPWARD,
      [](unsigned n, const H5E_error2_t* e, void* data) -> herr_t {
        if (n == 0 && e->desc) *static_cast<std::string*>(data) = e->desc;
        return 0;
      },
      &msg);
  H5Eclear2(H5E_DEFAULT);
  return msg;
}

[[noreturn]] void refuse(const fs::path& file, const std::string& what) {
  throw StateError("checkpoint '" + file.string() + "': " + what);
}

[[noreturn]] void write_fail(const fs::path& file, const std::string& what) {
  const std::string why = hdf5_reason();
  throw std::runtime_error("cannot write checkpoint '" + file.string() + "': " + what +
                           (why.empty() ? "" : " (" + why + ")"));
}

constexpr const char* kFormatAttr = "format_version";
constexpr const char* kVersionAttr = "lbdem_version";
constexpr const char* kChecksumAttr = "checksum";

template <class T>
hid_t native_type();
template <>
hid_t native_type<double>() {
  return H5T_NATIVE_DOUBLE;
}
template <>
hid_t native_type<std::int64_t>() {
  return H5T_NATIVE_INT64;
}
template <>
hid_t native_type<std::uint64_t>() {
  return H5T_NATIVE_UINT64;
}
template <>
hid_t native_type<std::int32_t>() {
  return H5T_NATIVE_INT32;
}
template <>
hid_t native_type<std::uint8_t>() {
  return H5T_NATIVE_UINT8;
}

/// File types: little-endian IEEE / two's complement, whatever the host.
template <class T>
hid_t file_type();
template <>
hid_t file_type<double>() {
  return H5T_IEEE_F64LE;
}
template <>
hid_t file_type<std::int64_t>() {
  return H5T_STD_I64LE;
}
template <>
hid_t file_type<std::uint64_t>() {
  return H5T_STD_U64LE;
}
template <>
hid_t file_type<std::int32_t>() {
  return H5T_STD_I32LE;
}
template <>
hid_t file_type<std::uint8_t>() {
  return H5T_STD_U8LE;
}

std::uint64_t strings_checksum(const std::vector<std::string>& v) {
  std::uint64_t h = checksum64(nullptr, 0, v.size());
  for (const std::string& s : v) {
    const std::uint64_t n = s.size();
    h = checksum64(&n, sizeof n, h);
    h = checksum64(s.data(), s.size(), h);
  }
  return h;
}

template <class T>
std::uint64_t entry_checksum(const std::vector<T>& v) {
  if constexpr (std::is_same_v<T, std::string>)
    return strings_checksum(v);
  else
    return checksum64(v.data(), v.size() * sizeof(T), v.size());
}

void write_u64_attr(hid_t obj, const char* name, std::uint64_t v, const fs::path& file) {
  Id space(H5Screate(H5S_SCALAR), H5Sclose);
  Id attr(H5Acreate2(obj, name, H5T_STD_U64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!attr.ok() || H5Awrite(attr.get(), H5T_NATIVE_UINT64, &v) < 0)
    write_fail(file, std::string("attribute ") + name);
}

void write_i64_attr(hid_t obj, const char* name, std::int64_t v, const fs::path& file) {
  Id space(H5Screate(H5S_SCALAR), H5Sclose);
  Id attr(H5Acreate2(obj, name, H5T_STD_I64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!attr.ok() || H5Awrite(attr.get(), H5T_NATIVE_INT64, &v) < 0)
    write_fail(file, std::string("attribute ") + name);
}

void write_string_attr(hid_t obj, const char* name, const std::string& v, const fs::path& file) {
  Id type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  Id space(H5Screate(H5S_SCALAR), H5Sclose);
  Id attr(H5Acreate2(obj, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  const char* p = v.c_str();
  if (!attr.ok() || H5Awrite(attr.get(), type.get(), &p) < 0)
    write_fail(file, std::string("attribute ") + name);
}

template <class T>
void write_entry(hid_t fid, hid_t lcpl, const std::string& name, const std::vector<T>& v,
                 const fs::path& file) {
  const hsize_t n = v.size();
  Id space(H5Screate_simple(1, &n, nullptr), H5Sclose);
  if constexpr (std::is_same_v<T, std::string>) {
    Id type(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(type.get(), H5T_VARIABLE);
    H5Tset_cset(type.get(), H5T_CSET_UTF8);
    Id ds(H5Dcreate2(fid, name.c_str(), type.get(), space.get(), lcpl, H5P_DEFAULT, H5P_DEFAULT),
          H5Dclose);
    if (!ds.ok()) write_fail(file, "dataset '" + name + "'");
    std::vector<const char*> ptr(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) ptr[i] = v[i].c_str();
    if (n > 0 && H5Dwrite(ds.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, ptr.data()) < 0)
      write_fail(file, "dataset '" + name + "'");
    write_u64_attr(ds.get(), kChecksumAttr, entry_checksum(v), file);
  } else {
    Id ds(
        H5Dcreate2(fid, name.c_str(), file_type<T>(), space.get(), lcpl, H5P_DEFAULT, H5P_DEFAULT),
        H5Dclose);
    if (!ds.ok()) write_fail(file, "dataset '" + name + "'");
    if (n > 0 && H5Dwrite(ds.get(), native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
      write_fail(file, "dataset '" + name + "'");
    write_u64_attr(ds.get(), kChecksumAttr, entry_checksum(v), file);
  }
}

template <class T>
std::vector<T> read_numbers(hid_t ds, hsize_t n, const fs::path& file, const std::string& name) {
  std::vector<T> v(n);
  if (n > 0 && H5Dread(ds, native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
    refuse(file, "entry '" + name + "' cannot be read (" + hdf5_reason() +
                     "): the file is corrupt or truncated");
  return v;
}

std::vector<std::string> read_strings(hid_t ds, hsize_t n, const fs::path& file,
                                      const std::string& name) {
  Id type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  std::vector<char*> ptr(n, nullptr);
  std::vector<std::string> v(n);
  if (n == 0) return v;
  if (H5Dread(ds, type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, ptr.data()) < 0)
    refuse(file, "entry '" + name + "' cannot be read (" + hdf5_reason() +
                     "): the file is corrupt or truncated");
  for (hsize_t i = 0; i < n; ++i) v[i] = ptr[i] ? ptr[i] : "";
  Id space(H5Dget_space(ds), H5Sclose);
  H5Dvlen_reclaim(type.get(), space.get(), H5P_DEFAULT, ptr.data());
  return v;
}

struct Visit {
  const fs::path* file;
  State* state;
  std::string error;
};

/// Read one dataset into the State (called by H5Ovisit for every object of the file).
template <class Info>
herr_t visit_object(hid_t root, const char* cname, const Info* info, void* data) {
  auto& vis = *static_cast<Visit*>(data);
  if (info->type != H5O_TYPE_DATASET) return 0;
  const std::string name = cname;
  const fs::path& file = *vis.file;
  try {
    Id ds(H5Dopen2(root, cname, H5P_DEFAULT), H5Dclose);
    if (!ds.ok()) refuse(file, "entry '" + name + "' cannot be opened (" + hdf5_reason() + ")");
    Id space(H5Dget_space(ds.get()), H5Sclose);
    if (H5Sget_simple_extent_ndims(space.get()) != 1)
      refuse(file, "entry '" + name + "' is not a 1D array: not an lbdem checkpoint");
    hsize_t n = 0;
    H5Sget_simple_extent_dims(space.get(), &n, nullptr);
    Id type(H5Dget_type(ds.get()), H5Tclose);
    const H5T_class_t cls = H5Tget_class(type.get());
    const std::size_t size = H5Tget_size(type.get());
    State::Entry entry;
    std::uint64_t sum = 0;
    auto take = [&](auto&& v) {
      sum = entry_checksum(v);
      entry = State::Entry(std::move(v));
    };
    if (cls == H5T_FLOAT && size == 8) {
      take(read_numbers<double>(ds.get(), n, file, name));
    } else if (cls == H5T_INTEGER) {
      const bool sgn = H5Tget_sign(type.get()) == H5T_SGN_2;
      if (size == 8 && sgn)
        take(read_numbers<std::int64_t>(ds.get(), n, file, name));
      else if (size == 8)
        take(read_numbers<std::uint64_t>(ds.get(), n, file, name));
      else if (size == 4 && sgn)
        take(read_numbers<std::int32_t>(ds.get(), n, file, name));
      else if (size == 1 && !sgn)
        take(read_numbers<std::uint8_t>(ds.get(), n, file, name));
      else
        refuse(file, "entry '" + name + "' has an integer type lbdem does not write");
    } else if (cls == H5T_STRING) {
      take(read_strings(ds.get(), n, file, name));
    } else {
      refuse(file, "entry '" + name + "' has a type lbdem does not write");
    }
    std::uint64_t stored = 0;
    Id attr(H5Aopen(ds.get(), kChecksumAttr, H5P_DEFAULT), H5Aclose);
    if (!attr.ok() || H5Aread(attr.get(), H5T_NATIVE_UINT64, &stored) < 0)
      refuse(file, "entry '" + name + "' has no checksum: not an lbdem checkpoint");
    if (stored != sum)
      refuse(file, "entry '" + name + "' does not match its checksum: the file is corrupt");
    vis.state->entries()[name] = std::move(entry);
  } catch (const StateError& e) {
    vis.error = e.what();
    return -1;
  }
  return 0;
}

Id open_for_reading(const fs::path& path) {
  quiet_hdf5();
  std::error_code ec;
  if (!fs::exists(path, ec)) refuse(path, "no such file");
  if (!fs::is_regular_file(path, ec)) refuse(path, "not a regular file");
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    refuse(path, "not an HDF5 file (or its header is damaged)");
  }
  Id fid(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!fid.ok()) {
    const std::string why = hdf5_reason();
    refuse(path, "cannot be opened: " + (why.empty() ? std::string("unknown HDF5 error") : why) +
                     " (a truncated or corrupt file: use an earlier checkpoint)");
  }
  return fid;
}

CheckpointInfo read_info(hid_t fid, const fs::path& path) {
  CheckpointInfo info;
  if (H5Aexists(fid, kFormatAttr) <= 0)
    refuse(path, "has no format_version attribute: not an lbdem checkpoint");
  {
    Id attr(H5Aopen(fid, kFormatAttr, H5P_DEFAULT), H5Aclose);
    if (!attr.ok() || H5Aread(attr.get(), H5T_NATIVE_INT64, &info.format_version) < 0)
      refuse(path, "format_version cannot be read (" + hdf5_reason() + ")");
  }
  if (H5Aexists(fid, kVersionAttr) > 0) {
    Id attr(H5Aopen(fid, kVersionAttr, H5P_DEFAULT), H5Aclose);
    Id type(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(type.get(), H5T_VARIABLE);
    H5Tset_cset(type.get(), H5T_CSET_UTF8);
    char* p = nullptr;
    if (attr.ok() && H5Aread(attr.get(), type.get(), &p) >= 0 && p) {
      info.lbdem_version = p;
      H5free_memory(p);
    }
  }
  return info;
}

}  // namespace

std::uint64_t checksum64(const void* data, std::size_t bytes, std::uint64_t seed) {
  // Word-wise multiply-xorshift mix (splitmix64 finaliser per 8 bytes), then the tail bytes.
  auto mix = [](std::uint64_t z) {
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  };
  std::uint64_t h = mix(seed + 0x9e3779b97f4a7c15ULL + bytes);
  const auto* p = static_cast<const unsigned char*>(data);
  std::size_t i = 0;
  for (; i + 8 <= bytes; i += 8) {
    std::uint64_t w;
    std::memcpy(&w, p + i, 8);
    h = mix(h ^ (w + 0x9e3779b97f4a7c15ULL)) + i;
  }
  std::uint64_t tail = 0;
  for (std::size_t k = 0; i < bytes; ++i, ++k) tail |= std::uint64_t(p[i]) << (8 * k);
  return mix(h ^ (tail + 0x632be59bd9b4e019ULL));
}

void write_checkpoint(const fs::path& path, const State& s) {
  quiet_hdf5();
  const fs::path tmp = fs::path(path.string() + ".tmp");
  std::error_code ec;
  fs::remove(tmp, ec);  // a leftover of a crash while writing
  // HDF5 builds the file in memory (the core driver, no backing store) and we write its image
  // ourselves: a full disk or a failing device is then an error of our write(2), and HDF5 never
  // holds a half-written file open (it used to close it again at exit, and crash there).
  std::vector<char> image;
  {
    Id fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    if (!fapl.ok() || H5Pset_fapl_core(fapl.get(), std::size_t{1} << 24, 0) < 0)
      write_fail(path, "cannot set up the in-memory file");
    Id fid(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()), H5Fclose);
    if (!fid.ok()) write_fail(path, "cannot create the in-memory file");
    Id lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
    H5Pset_create_intermediate_group(lcpl.get(), 1);
    write_i64_attr(fid.get(), kFormatAttr, kCheckpointFormat, path);
    write_string_attr(fid.get(), kVersionAttr, LBDEM_VERSION, path);
    for (const auto& [name, entry] : s.entries()) {
      if (name.empty() || name.front() == '/' || name.back() == '/' ||
          name.find("//") != std::string::npos)
        throw std::runtime_error("cannot write checkpoint '" + path.string() +
                                 "': invalid entry name '" + name + "'");
      std::visit([&](const auto& v) { write_entry(fid.get(), lcpl.get(), name, v, path); }, entry);
    }
    if (H5Fflush(fid.get(), H5F_SCOPE_GLOBAL) < 0) write_fail(path, "flush");
    const ssize_t size = H5Fget_file_image(fid.get(), nullptr, 0);
    if (size <= 0) write_fail(path, "cannot take the file image");
    image.resize(static_cast<std::size_t>(size));
    if (H5Fget_file_image(fid.get(), image.data(), image.size()) != size)
      write_fail(path, "cannot take the file image");
    if (!fid.close()) write_fail(path, "close");
  }
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0)
    throw std::runtime_error("cannot write checkpoint '" + path.string() + "': cannot create '" +
                             tmp.string() + "': " + std::strerror(errno));
  auto fail_fd = [&](const char* what, int err) {
    ::close(fd);
    fs::remove(tmp, ec);
    throw std::runtime_error("cannot write checkpoint '" + path.string() + "': " + what + " of '" +
                             tmp.string() + "' failed: " + std::strerror(err));
  };
  for (std::size_t done = 0; done < image.size();) {
    const ssize_t n = ::write(fd, image.data() + done, image.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail_fd("write", n < 0 ? errno : ENOSPC);
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) fail_fd("fsync", errno);
  if (::close(fd) != 0) {
    const int err = errno;
    fs::remove(tmp, ec);
    throw std::runtime_error("cannot write checkpoint '" + path.string() + "': close of '" +
                             tmp.string() + "' failed: " + std::strerror(err));
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw std::runtime_error("cannot write checkpoint '" + path.string() + "': rename from '" +
                             tmp.string() + "' failed: " + ec.message());
  }
  const fs::path dir = path.parent_path().empty() ? fs::path(".") : path.parent_path();
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {  // make the rename durable (best effort)
    (void)::fsync(dfd);
    ::close(dfd);
  }
}

CheckpointInfo checkpoint_info(const fs::path& path) {
  Id fid = open_for_reading(path);
  return read_info(fid.get(), path);
}

State read_checkpoint(const fs::path& path) {
  Id fid = open_for_reading(path);
  const CheckpointInfo info = read_info(fid.get(), path);
  if (info.format_version != kCheckpointFormat)
    refuse(path, "has format version " + std::to_string(info.format_version) +
                     " (written by lbdem " +
                     (info.lbdem_version.empty() ? std::string("?") : info.lbdem_version) +
                     "); this lbdem " + LBDEM_VERSION + " reads format version " +
                     std::to_string(kCheckpointFormat) +
                     " only: continue the run with the lbdem that wrote it");
  State s;
  Visit vis{&path, &s, {}};
#if H5_VERSION_GE(1, 12, 0)
  const herr_t r = H5Ovisit3(fid.get(), H5_INDEX_NAME, H5_ITER_INC, visit_object<H5O_info2_t>, &vis,
                             H5O_INFO_BASIC);
#else
  const herr_t r = H5Ovisit2(fid.get(), H5_INDEX_NAME, H5_ITER_INC, visit_object<H5O_info_t>, &vis,
                             H5O_INFO_BASIC);
#endif
  if (!vis.error.empty()) throw StateError(vis.error);
  if (r < 0)
    refuse(path, "cannot be read (" + hdf5_reason() + "): the file is corrupt or truncated");
  return s;
}

}  // namespace lbdem::io
