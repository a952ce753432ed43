// Time-series outputs: run.pvd (ParaView collection) and series.csv. Both are rewritten
// atomically, so each is complete after every write.
#pragma once
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace lbdem::io {

/// A ParaView .pvd collection: one <DataSet> per (time, part, file).
class PvdSeries {
 public:
  explicit PvdSeries(std::filesystem::path path) : path_(std::move(path)) {}
  /// `part` distinguishes fluid (0) and particles (1) at the same time step; `name` is the
  /// block name ParaView shows ("fluid", "particles").
  void add(double time_s, int part, const std::string& file_relative, const std::string& name = {});
  void write() const;  ///< atomically rewrite the .pvd
  std::size_t size() const { return entries_.size(); }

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

 private:
  std::filesystem::path path_;
  std::vector<std::string> names_;
  std::vector<std::vector<double>> rows_;
};

}  // namespace lbdem::io
