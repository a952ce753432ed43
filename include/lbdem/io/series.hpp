// Time-series outputs: run.pvd (ParaView collection) and series.csv. Both are rewritten
// atomically, so each is complete after every write.
#pragma once
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace lbdem::io {

class State;

/// A ParaView .pvd collection: one <DataSet> per (time, part, file).
class PvdSeries {
 public:
  explicit PvdSeries(std::filesystem::path path) : path_(std::move(path)) {}
  /// `part` distinguishes fluid (0) and particles (1) at the same time step; `name` is the
  /// block name ParaView shows ("fluid", "particles").
  void add(double time_s, int part, const std::string& file_relative, const std::string& name = {});
  void write() const;  ///< atomically rewrite the .pvd
  std::size_t size() const { return entries_.size(); }
  /// The entries' file names (relative to the folder of run.pvd), in order.
  std::vector<std::string> files() const {
    std::vector<std::string> f;
    for (const Entry& e : entries_) f.push_back(e.file);
    return f;
  }
  /// Drop the entries whose file name satisfies `drop`; returns how many were dropped.
  template <class Pred>
  std::size_t drop_if(Pred drop) {
    const std::size_t n = entries_.size();
    std::erase_if(entries_, [&](const Entry& e) { return drop(e.file); });
    return n - entries_.size();
  }
  /// Checkpoint: the first `n` entries under prefix + "pvd_*" (a restart rewrites run.pvd with
  /// exactly these and continues from there: no gap, no duplicate).
  void save(State& s, const std::string& prefix, std::size_t n) const;
  /// Replace the entries by those save() wrote. Throws StateError.
  void load(const State& s, const std::string& prefix);

 private:
  struct Entry {
    double time;
    int part;
    std::string file;
    std::string name;
  };
  std::filesystem::path path_;
  std::vector<Entry> entries_;
};

/// series.csv: a header from the first row's names; later rows must have the same names.
class CsvSeries {
 public:
  explicit CsvSeries(std::filesystem::path path) : path_(std::move(path)) {}
  void add(const std::vector<std::pair<std::string, double>>& row);
  void write() const;  ///< atomically rewrite the file with all rows so far
  std::size_t rows() const { return rows_.size(); }
  /// Checkpoint: the header and the first `n` rows under prefix + "series_*" (values stored
  /// bitwise, so the rewritten file has the same bytes).
  void save(State& s, const std::string& prefix, std::size_t n) const;
  /// Replace header and rows by those save() wrote. Throws StateError.
  void load(const State& s, const std::string& prefix);

 private:
  std::filesystem::path path_;
  std::vector<std::string> names_;
  std::vector<std::vector<double>> rows_;
};

}  // namespace lbdem::io
