// The state of a run as named arrays (design.md: HDF5 checkpoints). Every module writes what it
// needs to continue bit for bit into one State (names prefixed by the module, "fluid/f",
// "particles/x", ...), and reads it back after initialize(); the checkpoint file
// (io/checkpoint.hpp) stores a State as HDF5 datasets, one per entry. Header-only: modules
// fill a State without linking HDF5.
#pragma once
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

namespace lbdem::io {

/// A checkpoint that cannot be used (missing entry, wrong type or length, other deck or
/// version, truncated file). The message names the entry or the file.
class StateError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class State {
 public:
  using Entry =
      std::variant<std::vector<double>, std::vector<std::int64_t>, std::vector<std::uint64_t>,
                   std::vector<std::int32_t>, std::vector<std::uint8_t>, std::vector<std::string>>;

  /// Store a copy of v under `name` (replaces an earlier entry of that name).
  template <class T>
  void put(const std::string& name, const std::vector<T>& v) {
    entries_[name] = Entry(std::in_place_type<std::vector<T>>, v);
  }
  template <class T>
  void put(const std::string& name, std::vector<T>&& v) {
    entries_[name] = Entry(std::in_place_type<std::vector<T>>, std::move(v));
  }
  /// One number (stored as a length-1 array of its type).
  void put_scalar(const std::string& name, double v) { put(name, std::vector<double>{v}); }
  void put_scalar(const std::string& name, std::int64_t v) {
    put(name, std::vector<std::int64_t>{v});
  }
  void put_scalar(const std::string& name, std::uint64_t v) {
    put(name, std::vector<std::uint64_t>{v});
  }
  void put_string(const std::string& name, const std::string& v) {
    put(name, std::vector<std::string>{v});
  }

  bool has(const std::string& name) const { return entries_.count(name) != 0; }

  /// The array stored under `name`; StateError when it is missing or of another type.
  template <class T>
  const std::vector<T>& get(const std::string& name) const {
    const auto it = entries_.find(name);
    if (it == entries_.end())
      throw StateError("checkpoint has no entry '" + name +
                       "' (written by another deck or an "
                       "older lbdem?)");
    const auto* v = std::get_if<std::vector<T>>(&it->second);
    if (!v) throw StateError("checkpoint entry '" + name + "' has another type than expected");
    return *v;
  }
  /// get() that also checks the length.
  template <class T>
  const std::vector<T>& get(const std::string& name, std::size_t n) const {
    const auto& v = get<T>(name);
    if (v.size() != n)
      throw StateError("checkpoint entry '" + name + "' has " + std::to_string(v.size()) +
                       " values, this deck needs " + std::to_string(n));
    return v;
  }
  /// Copy entry `name` into out (same length required when out is not empty... any length
  /// when it is): convenience for members.
  template <class T>
  void get_into(const std::string& name, std::vector<T>& out) const {
    out = get<T>(name);
  }
  double scalar(const std::string& name) const { return get<double>(name, 1)[0]; }
  std::int64_t integer(const std::string& name) const { return get<std::int64_t>(name, 1)[0]; }
  std::uint64_t unsigned_integer(const std::string& name) const {
    return get<std::uint64_t>(name, 1)[0];
  }
  const std::string& string(const std::string& name) const { return get<std::string>(name, 1)[0]; }

  const std::map<std::string, Entry>& entries() const { return entries_; }
  std::map<std::string, Entry>& entries() { return entries_; }

 private:
  std::map<std::string, Entry> entries_;
};

}  // namespace lbdem::io
