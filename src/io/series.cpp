// run.pvd (ParaView collection) and series.csv, each rewritten atomically on write().
// Numbers are printed as the shortest text that reads back to the same double
// (std::to_chars), so a time or a series value survives the round trip exactly.
#include "lbdem/io/series.hpp"

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <stdexcept>

#include "lbdem/io/atomic_file.hpp"
#include "lbdem/io/state.hpp"

namespace lbdem::io {
namespace {

/// Shortest round-trip representation of `v` ("nan", "inf", "-inf" for non-finite values).
void append_number(std::string& out, double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}

std::string xml_attribute(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

/// RFC 4180 quoting, only where a name needs it.
std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + '"';
}

}  // namespace

void PvdSeries::add(double time_s, int part, const std::string& file_relative,
                    const std::string& name) {
  if (file_relative.empty()) {
    throw std::runtime_error("PvdSeries '" + path_.string() + "': empty file name");
  }
  entries_.push_back({time_s, part, file_relative, name});
}

void PvdSeries::write() const {
  std::string xml;
  xml.reserve(128 + entries_.size() * 96);
  xml += "<?xml version=\"1.0\"?>\n";
  xml += "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n";
  xml += "  <Collection>\n";
  for (const Entry& e : entries_) {
    xml += "    <DataSet timestep=\"";
    append_number(xml, e.time);
    xml += "\" group=\"\" part=\"";
    xml += std::to_string(e.part);
    if (!e.name.empty()) {
      xml += "\" name=\"";
      xml += xml_attribute(e.name);
    }
    xml += "\" file=\"";
    xml += xml_attribute(e.file);
    xml += "\"/>\n";
  }
  xml += "  </Collection>\n";
  xml += "</VTKFile>\n";
  write_atomically(path_, xml);
}

void CsvSeries::add(const std::vector<std::pair<std::string, double>>& row) {
  if (rows_.empty() && names_.empty()) {
    for (const auto& [name, value] : row) {
      if (name.empty()) {
        throw std::runtime_error("series '" + path_.string() + "': empty column name");
      }
      names_.push_back(name);
    }
  } else {
    bool same = row.size() == names_.size();
    for (std::size_t i = 0; same && i < row.size(); ++i) same = row[i].first == names_[i];
    if (!same) {
      std::string got, want;
      for (const auto& [name, value] : row) got += (got.empty() ? "" : ",") + name;
      for (const auto& name : names_) want += (want.empty() ? "" : ",") + name;
      throw std::runtime_error("series '" + path_.string() + "': row " +
                               std::to_string(rows_.size() + 1) + " has columns [" + got +
                               "] but the header is [" + want +
                               "]; every row must have the same names in the same order");
    }
  }
  std::vector<double> values;
  values.reserve(row.size());
  for (const auto& [name, value] : row) values.push_back(value);
  rows_.push_back(std::move(values));
}

void CsvSeries::write() const {
  std::string text;
  text.reserve(64 + rows_.size() * names_.size() * 24);
  for (std::size_t i = 0; i < names_.size(); ++i) {
    if (i) text += ',';
    text += csv_field(names_[i]);
  }
  text += '\n';
  for (const auto& row : rows_) {
    for (std::size_t i = 0; i < row.size(); ++i) {
      if (i) text += ',';
      append_number(text, row[i]);
    }
    text += '\n';
  }
  write_atomically(path_, text);
}

void PvdSeries::save(State& s, const std::string& prefix, std::size_t n) const {
  n = std::min(n, entries_.size());
  std::vector<double> t(n);
  std::vector<std::int32_t> part(n);
  std::vector<std::string> file(n), name(n);
  for (std::size_t i = 0; i < n; ++i) {
    t[i] = entries_[i].time;
    part[i] = entries_[i].part;
    file[i] = entries_[i].file;
    name[i] = entries_[i].name;
  }
  s.put(prefix + "pvd_time", std::move(t));
  s.put(prefix + "pvd_part", std::move(part));
  s.put(prefix + "pvd_file", std::move(file));
  s.put(prefix + "pvd_name", std::move(name));
}

void PvdSeries::load(const State& s, const std::string& prefix) {
  const auto& t = s.get<double>(prefix + "pvd_time");
  const auto& part = s.get<std::int32_t>(prefix + "pvd_part", t.size());
  const auto& file = s.get<std::string>(prefix + "pvd_file", t.size());
  const auto& name = s.get<std::string>(prefix + "pvd_name", t.size());
  entries_.clear();
  for (std::size_t i = 0; i < t.size(); ++i) entries_.push_back({t[i], part[i], file[i], name[i]});
}

void CsvSeries::save(State& s, const std::string& prefix, std::size_t n) const {
  n = std::min(n, rows_.size());
  std::vector<double> flat;
  flat.reserve(n * names_.size());
  for (std::size_t r = 0; r < n; ++r) flat.insert(flat.end(), rows_[r].begin(), rows_[r].end());
  s.put(prefix + "series_names", names_);
  s.put(prefix + "series_values", std::move(flat));
}

void CsvSeries::load(const State& s, const std::string& prefix) {
  const auto& names = s.get<std::string>(prefix + "series_names");
  const auto& flat = s.get<double>(prefix + "series_values");
  if (names.empty() ? !flat.empty() : flat.size() % names.size() != 0)
    throw StateError("checkpoint entry '" + prefix + "series_values' has " +
                     std::to_string(flat.size()) + " values, not a multiple of the " +
                     std::to_string(names.size()) + " columns");
  names_ = names;
  rows_.clear();
  for (std::size_t k = 0; k < flat.size(); k += names.size())
    rows_.emplace_back(flat.begin() + static_cast<std::ptrdiff_t>(k),
                       flat.begin() + static_cast<std::ptrdiff_t>(k + names.size()));
}

}  // namespace lbdem::io
