#include "lbdem/scene/deck.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "lbdem/core/error.hpp"

namespace lbdem::scene {

// ---------------------------------------------------------------- helpers

std::string json_quote(std::string_view s) {
  std::string out = "\"";
  for (char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20)
          out += fmt::format("\\u{:04x}", static_cast<int>(c));
        else
          out += c;
    }
  }
  return out + "\"";
}

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[64];
  auto [p, ec] = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, p);
  // TOML needs a decimal point or exponent for floats.
  if (s.find_first_of(".eE") == std::string::npos && s.find("inf") == std::string::npos) s += ".0";
  return s;
}

namespace {

const char* type_name(ValueType t) {
  switch (t) {
    case ValueType::kReal:
      return "number";
    case ValueType::kInt:
      return "integer";
    case ValueType::kBool:
      return "boolean";
    case ValueType::kString:
      return "string";
    case ValueType::kRealList:
      return "array of numbers";
    case ValueType::kStringList:
      return "array of strings";
  }
  return "?";
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] != b[j - 1])});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string format_value(const Value& v) {
  struct V {
    std::string operator()(std::monostate) const { return "(none)"; }
    std::string operator()(double d) const { return fmt::format("{:g}", d); }
    std::string operator()(long long i) const { return std::to_string(i); }
    std::string operator()(bool b) const { return b ? "true" : "false"; }
    std::string operator()(const std::string& s) const { return "\"" + s + "\""; }
    std::string operator()(const std::vector<double>& l) const {
      std::string s = "[";
      for (std::size_t i = 0; i < l.size(); ++i) s += (i ? ", " : "") + fmt::format("{:g}", l[i]);
      return s + "]";
    }
    std::string operator()(const std::vector<std::string>& l) const {
      std::string s = "[";
      for (std::size_t i = 0; i < l.size(); ++i) s += (i ? ", \"" : "\"") + l[i] + "\"";
      return s + "]";
    }
  };
  return std::visit(V{}, v);
}

std::string range_text(const KeySpec& s) {
  std::string r;
  if (s.min && s.max)
    r = fmt::format("{}{:g}, {:g}{}", s.min_exclusive ? "(" : "[", *s.min, *s.max,
                    s.max_exclusive ? ")" : "]");
  else if (s.min)
    r = fmt::format("{} {:g}", s.min_exclusive ? ">" : "≥", *s.min);
  else if (s.max)
    r = fmt::format("{} {:g}", s.max_exclusive ? "<" : "≤", *s.max);
  if (!s.choices.empty()) {
    std::string c;
    for (std::size_t i = 0; i < s.choices.size(); ++i) c += (i ? " \\| " : "") + s.choices[i];
    r = r.empty() ? c : r + "; " + c;
  }
  if (s.type == ValueType::kRealList || s.type == ValueType::kStringList) {
    std::string len;
    if (s.max_len == static_cast<std::size_t>(-1))
      len = s.min_len ? fmt::format("length ≥ {}", s.min_len) : "";
    else if (s.min_len == s.max_len)
      len = fmt::format("length {}", s.min_len);
    else
      len = fmt::format("length {}–{}", s.min_len, s.max_len);
    if (!len.empty()) r = r.empty() ? len : r + "; " + len;
  }
  return r.empty() ? "—" : r;
}

}  // namespace

// ---------------------------------------------------------------- Schema

Schema& Schema::table(std::string name, std::string doc, bool optional) {
  tables_.push_back({std::move(name), std::move(doc), optional});
  return *this;
}

Schema& Schema::disabled_table(std::string name, std::string why) {
  disabled_.emplace_back(std::move(name), std::move(why));
  return *this;
}

const std::string* Schema::disabled(std::string_view name) const {
  const std::string_view top = name.substr(0, name.find('.'));
  for (const auto& [t, why] : disabled_)
    if (t == top) return &why;
  return nullptr;
}

KeyBuilder Schema::add(const std::string& key, ValueType t, std::string unit, std::string doc) {
  if (find_key(key)) throw std::logic_error("schema: key declared twice: " + key);
  const auto dot = key.rfind('.');
  if (dot == std::string::npos || !find_table(key.substr(0, dot)))
    throw std::logic_error("schema: key outside a declared table: " + key);
  KeySpec s;
  s.key = key;
  s.type = t;
  s.unit = std::move(unit);
  s.doc = std::move(doc);
  keys_.push_back(std::move(s));
  return KeyBuilder(keys_.back());
}

KeyBuilder Schema::real(const std::string& k, std::string u, std::string d) {
  return add(k, ValueType::kReal, std::move(u), std::move(d));
}
KeyBuilder Schema::integer(const std::string& k, std::string u, std::string d) {
  return add(k, ValueType::kInt, std::move(u), std::move(d));
}
KeyBuilder Schema::boolean(const std::string& k, std::string d) {
  return add(k, ValueType::kBool, "-", std::move(d));
}
KeyBuilder Schema::string(const std::string& k, std::string d) {
  return add(k, ValueType::kString, "-", std::move(d));
}
KeyBuilder Schema::reals(const std::string& k, std::string u, std::string d) {
  return add(k, ValueType::kRealList, std::move(u), std::move(d));
}
KeyBuilder Schema::strings(const std::string& k, std::string d) {
  return add(k, ValueType::kStringList, "-", std::move(d));
}

const KeySpec* Schema::find_key(std::string_view key) const {
  for (const auto& k : keys_)
    if (k.key == key) return &k;
  return nullptr;
}

const TableSpec* Schema::find_table(std::string_view name) const {
  for (const auto& t : tables_)
    if (t.name == name) return &t;
  return nullptr;
}

std::string Schema::suggest(std::string_view unknown) const {
  std::string best;
  std::size_t best_d = std::max<std::size_t>(3, unknown.size() / 3) + 1;
  auto consider = [&](const std::string& name) {
    const std::size_t d = edit_distance(unknown, name);
    if (d < best_d) best_d = d, best = name;
  };
  for (const auto& k : keys_) consider(k.key);
  for (const auto& t : tables_) consider(t.name);
  return best;
}

std::string Schema::markdown() const {
  std::string md;
  for (const auto& t : tables_) {
    md += fmt::format("\n## `[{}]`\n\n{}{}\n\n", t.name, t.doc,
                      t.optional ? " *Optional table: its presence switches the module on.*" : "");
    md += "| key | type | unit | default | range | meaning |\n|---|---|---|---|---|---|\n";
    for (const auto& k : keys_) {
      const auto dot = k.key.rfind('.');
      if (k.key.substr(0, dot) != t.name) continue;
      std::string def = k.required ? "**required**"
                        : !std::holds_alternative<std::monostate>(k.fallback)
                            ? "`" + format_value(k.fallback) + "`"
                        : !k.fallback_doc.empty() ? k.fallback_doc
                                                  : "(unset)";
      md += fmt::format("| `{}` | {} | {} | {} | {} | {} |\n", k.key.substr(dot + 1),
                        k.integer_text ? "string or integer" : type_name(k.type),
                        k.unit.empty() ? "-" : k.unit, def, range_text(k), k.doc);
    }
  }
  return md;
}

// ---------------------------------------------------------------- Deck parsing

namespace {

struct Parser {
  const Schema& schema;
  std::string file;
  std::map<std::string, Value, std::less<>>& values;
  std::map<std::string, std::string, std::less<>>& where;
  std::vector<std::string>& tables;
  std::map<std::string, bool> from_override;

  [[noreturn]] void fail(const std::string& key, const std::string& at, const std::string& msg) {
    throw DeckError(key, at, msg);
  }

  std::string at(const toml::node& n, const std::string& key) const {
    auto it = from_override.find(key);
    if (it != from_override.end() && it->second) return "--set";
    // A node without a source line was made by --set (a table a --set key created on its way).
    if (n.source().begin.line == 0) return "--set";
    return fmt::format("{}:{}", file, n.source().begin.line);
  }

  double number(const toml::node& n, const std::string& key, const std::string& loc) {
    if (auto d = n.as_floating_point()) return d->get();
    if (auto i = n.as_integer()) return static_cast<double>(i->get());
    fail(key, loc, "expected a number");
  }

  void check_number(const KeySpec& s, double v, const std::string& loc) {
    if (!std::isfinite(v)) fail(s.key, loc, fmt::format("value {} is not finite", v));
    const bool lo_bad = s.min && (s.min_exclusive ? v <= *s.min : v < *s.min);
    const bool hi_bad = s.max && (s.max_exclusive ? v >= *s.max : v > *s.max);
    if (lo_bad || hi_bad)
      fail(s.key, loc,
           fmt::format("value {:g} is out of range: allowed {} {}", v, range_text(s),
                       s.unit.empty() || s.unit == "-" ? "" : "(" + s.unit + ")"));
  }

  void check_choice(const KeySpec& s, const std::string& v, const std::string& loc) {
    if (s.choices.empty()) return;
    if (std::find(s.choices.begin(), s.choices.end(), v) != s.choices.end()) return;
    std::string c;
    for (std::size_t i = 0; i < s.choices.size(); ++i) c += (i ? ", " : "") + s.choices[i];
    fail(s.key, loc, fmt::format("\"{}\" is not one of: {}", v, c));
  }

  Value convert(const KeySpec& s, const toml::node& n, const std::string& loc) {
    auto wrong = [&]() {
      fail(s.key, loc,
           fmt::format("wrong type: expected {}",
                       s.integer_text ? "a string or an integer" : type_name(s.type)));
    };
    switch (s.type) {
      case ValueType::kReal: {
        if (!n.is_number()) wrong();
        const double v = number(n, s.key, loc);
        check_number(s, v, loc);
        return v;
      }
      case ValueType::kInt: {
        if (!n.is_integer()) wrong();
        const long long v = n.as_integer()->get();
        check_number(s, static_cast<double>(v), loc);
        return v;
      }
      case ValueType::kBool:
        if (!n.is_boolean()) wrong();
        return n.as_boolean()->get();
      case ValueType::kString: {
        if (s.integer_text && n.is_integer()) return std::to_string(n.as_integer()->get());
        if (!n.is_string()) wrong();
        std::string v = n.as_string()->get();
        check_choice(s, v, loc);
        return v;
      }
      case ValueType::kRealList: {
        const toml::array* a = n.as_array();
        if (!a) wrong();
        std::vector<double> out;
        for (const auto& e : *a) {
          if (!e.is_number()) wrong();
          out.push_back(number(e, s.key, loc));
          check_number(s, out.back(), loc);
        }
        check_length(s, out.size(), loc);
        return out;
      }
      case ValueType::kStringList: {
        const toml::array* a = n.as_array();
        if (!a) wrong();
        std::vector<std::string> out;
        for (const auto& e : *a) {
          if (!e.is_string()) wrong();
          out.push_back(e.as_string()->get());
          check_choice(s, out.back(), loc);
        }
        check_length(s, out.size(), loc);
        return out;
      }
    }
    wrong();
    return {};
  }

  void check_length(const KeySpec& s, std::size_t len, const std::string& loc) {
    if (len < s.min_len || len > s.max_len)
      fail(s.key, loc, fmt::format("array has {} elements; allowed: {}", len, range_text(s)));
  }

  void walk(const toml::table& t, const std::string& prefix) {
    for (auto&& [k, node] : t) {
      const std::string name =
          prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
      const std::string loc = at(node, name);
      if (const std::string* why = schema.disabled(name)) fail(name, loc, *why);
      if (node.is_table()) {
        if (!schema.find_table(name)) {
          const std::string s = schema.suggest(name);
          fail(name, loc, "unknown table" + (s.empty() ? "" : "; did you mean [" + s + "]?"));
        }
        tables.push_back(name);
        walk(*node.as_table(), name);
        continue;
      }
      const KeySpec* spec = schema.find_key(name);
      if (!spec) {
        const std::string s = schema.suggest(name);
        fail(name, loc, "unknown key" + (s.empty() ? "" : "; did you mean " + s + "?"));
      }
      values[name] = convert(*spec, node, loc);
      where[name] = loc;
    }
  }
};

void apply_override(toml::table& root, const std::string& kv,
                    std::map<std::string, bool>& from_override) {
  const auto eq = kv.find('=');
  if (eq == std::string::npos || eq == 0)
    throw DeckError(kv, "--set", "expected key=value, e.g. --set fluid.tau=0.8");
  const std::string key = kv.substr(0, eq);
  const std::string val = kv.substr(eq + 1);
  if (kv.find_first_of("\n\r") != std::string::npos)
    throw DeckError(key.substr(0, key.find_first_of("\n\r")), "--set",
                    "the value contains a line break: give one value on one line");
  // Parse the value as TOML; a bare word becomes a string.
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + val);
  } catch (const toml::parse_error&) {
    parsed = toml::table{{"v", val}};
  }
  toml::table* t = &root;
  std::size_t start = 0;
  for (std::size_t dot; (dot = key.find('.', start)) != std::string::npos; start = dot + 1) {
    const std::string part = key.substr(start, dot - start);
    toml::node* n = t->get(part);
    if (!n) {
      t->insert(part, toml::table{});
      n = t->get(part);
    }
    if (!n->is_table()) throw DeckError(key, "--set", "'" + part + "' is a value, not a table");
    t = n->as_table();
  }
  t->insert_or_assign(key.substr(start), *parsed.get("v"));
  from_override[key] = true;
}

}  // namespace

Deck Deck::from_string(std::string_view text, const Schema& schema,
                       const std::vector<std::string>& overrides, std::string source) {
  Deck d;
  d.schema_ = &schema;
  d.source_ = source;
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw DeckError(source, fmt::format("{}:{}", source, e.source().begin.line),
                    fmt::format("TOML syntax error: {}", e.description()));
  }
  std::map<std::string, bool> from_override;
  for (const auto& kv : overrides) apply_override(root, kv, from_override);
  Parser p{schema, source, d.values_, d.where_, d.present_tables_, from_override};
  p.walk(root, "");
  // Parent tables of present sub-tables are present too ([particles.contact] ⇒ [particles]).
  for (std::size_t i = 0; i < d.present_tables_.size(); ++i) {
    const std::string t = d.present_tables_[i];
    for (auto dot = t.rfind('.'); dot != std::string::npos; dot = t.rfind('.', dot - 1)) {
      const std::string parent = t.substr(0, dot);
      if (std::find(d.present_tables_.begin(), d.present_tables_.end(), parent) ==
          d.present_tables_.end())
        d.present_tables_.push_back(parent);
      if (dot == 0) break;
    }
  }
  // Fill defaults for resolved tables; required keys must be there.
  for (const auto& spec : schema.keys()) {
    const auto dot = spec.key.rfind('.');
    const std::string table = spec.key.substr(0, dot);
    const TableSpec* ts = schema.find_table(table);
    // A sub-table is resolved when its top-level table is present (or is non-optional).
    const std::string top = table.substr(0, table.find('.'));
    const TableSpec* top_spec = schema.find_table(top);
    const bool resolved =
        d.has(table) || (ts && !ts->optional && (d.has(top) || !top_spec || !top_spec->optional));
    if (!resolved || d.values_.count(spec.key)) continue;
    if (spec.required)
      throw DeckError(spec.key, source,
                      fmt::format("missing required key in [{}] ({})", table, spec.doc));
    if (!std::holds_alternative<std::monostate>(spec.fallback)) {
      d.values_[spec.key] = spec.fallback;
      d.where_[spec.key] = "default";
    }
  }
  return d;
}

Deck Deck::from_file(const std::filesystem::path& path, const Schema& schema,
                     const std::vector<std::string>& overrides) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DeckError(path.string(), "file", "cannot open deck file");
  // Read at most kMaxDeckBytes (a deck listing 10⁶ particles is ~50 MB): /dev/zero or a
  // runaway pipe is refused instead of read until memory runs out.
  constexpr std::size_t kMaxDeckBytes = std::size_t{256} << 20;
  std::string text;
  char buf[1 << 16];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    const auto n = static_cast<std::size_t>(in.gcount());
    if (std::memchr(buf, 0, n))
      throw DeckError(path.string(), "file", "the deck holds NUL bytes: not a TOML text file");
    text.append(buf, n);
    if (text.size() > kMaxDeckBytes)
      throw DeckError(
          path.string(), "file",
          fmt::format("the deck is larger than {} MiB: not a deck file", kMaxDeckBytes >> 20));
  }
  return from_string(text, schema, overrides, path.string());
}

// ---------------------------------------------------------------- Deck access

bool Deck::has(std::string_view table) const {
  return std::find(present_tables_.begin(), present_tables_.end(), table) != present_tables_.end();
}

bool Deck::given(std::string_view key) const {
  auto it = where_.find(key);
  return it != where_.end() && it->second != "default";
}

std::pair<bool, bool> Deck::either(std::string_view a, std::string_view b) const {
  bool ga = given(a), gb = given(b);
  if (ga && gb) {
    const bool sa = where(a) == "--set", sb = where(b) == "--set";
    if (sa == sb) fail(b, fmt::format("give either {} or {}, not both", a, b));
    (sa ? gb : ga) = false;
    // the deck's value is replaced by the --set of the other: the resolved deck leaves it out
    const std::string gone(sa ? b : a);
    if (std::find(superseded_.begin(), superseded_.end(), gone) == superseded_.end())
      superseded_.push_back(gone);
  }
  return {ga, gb};
}

bool Deck::has_value(std::string_view key) const {
  return values_.count(key) > 0;
}

const Value& Deck::get(std::string_view key, ValueType t) const {
  const KeySpec* s = schema_->find_key(key);
  if (!s || s->type != t)
    throw std::logic_error(
        fmt::format("deck: key {} read as {} but declared otherwise", key, type_name(t)));
  auto it = values_.find(key);
  if (it == values_.end())
    throw DeckError(std::string(key), source_.string(), "no value given and no default: set it");
  return it->second;
}

double Deck::real(std::string_view k) const {
  return std::get<double>(get(k, ValueType::kReal));
}
long long Deck::integer(std::string_view k) const {
  return std::get<long long>(get(k, ValueType::kInt));
}
bool Deck::boolean(std::string_view k) const {
  return std::get<bool>(get(k, ValueType::kBool));
}
const std::string& Deck::string(std::string_view k) const {
  return std::get<std::string>(get(k, ValueType::kString));
}
const std::vector<double>& Deck::reals(std::string_view k) const {
  return std::get<std::vector<double>>(get(k, ValueType::kRealList));
}
const std::vector<std::string>& Deck::strings(std::string_view k) const {
  return std::get<std::vector<std::string>>(get(k, ValueType::kStringList));
}

std::string Deck::where(std::string_view key) const {
  auto it = where_.find(key);
  return it == where_.end() ? "default" : it->second;
}

void Deck::fail(std::string_view key, const std::string& message) const {
  throw DeckError(std::string(key), where(key), message);
}

std::string Deck::to_toml() const {
  // Given values (deck and --set) as keys; defaults as comments, so that reading the file back
  // gives the same deck and a reader still sees every value that was used.
  std::string out = "# resolved deck: given values, with defaults shown as comments\n";
  for (const auto& t : schema_->tables()) {
    std::string body;
    for (const auto& [k, v] : values_) {
      const auto dot = k.rfind('.');
      if (k.substr(0, dot) != t.name) continue;
      // TOML values that read back exactly: shortest round-trip numbers, escaped strings
      // (JSON's escapes are TOML's basic-string escapes)
      std::string val;
      if (std::holds_alternative<double>(v)) {
        val = json_number(std::get<double>(v));
      } else if (const auto* str = std::get_if<std::string>(&v)) {
        val = json_quote(*str);
      } else if (const auto* l = std::get_if<std::vector<double>>(&v)) {
        val = "[";
        for (std::size_t i = 0; i < l->size(); ++i) val += (i ? ", " : "") + json_number((*l)[i]);
        val += "]";
      } else if (const auto* l = std::get_if<std::vector<std::string>>(&v)) {
        val = "[";
        for (std::size_t i = 0; i < l->size(); ++i) val += (i ? ", " : "") + json_quote((*l)[i]);
        val += "]";
      } else {
        val = format_value(v);
      }
      const bool gone = std::find(superseded_.begin(), superseded_.end(), k) != superseded_.end();
      if (gone) {
        body += "# " + k.substr(dot + 1) + " = " + val + "  (replaced by a --set of the other)\n";
        continue;
      }
      body += (given(k) ? "" : "# ") + k.substr(dot + 1) + " = " + val +
              (given(k) ? "\n" : "  (default)\n");
    }
    if (has(t.name) || !body.empty()) out += "\n[" + t.name + "]\n" + body;
  }
  return out;
}

std::string Deck::to_json() const {
  std::string out = "{";
  bool first = true;
  for (const auto& [k, v] : values_) {
    if (std::find(superseded_.begin(), superseded_.end(), k) != superseded_.end()) continue;
    out += (first ? "" : ", ") + json_quote(k) + ": ";
    first = false;
    struct V {
      std::string operator()(std::monostate) const { return "null"; }
      std::string operator()(double d) const { return json_number(d); }
      std::string operator()(long long i) const { return std::to_string(i); }
      std::string operator()(bool b) const { return b ? "true" : "false"; }
      std::string operator()(const std::string& s) const { return json_quote(s); }
      std::string operator()(const std::vector<double>& l) const {
        std::string s = "[";
        for (std::size_t i = 0; i < l.size(); ++i) s += (i ? ", " : "") + json_number(l[i]);
        return s + "]";
      }
      std::string operator()(const std::vector<std::string>& l) const {
        std::string s = "[";
        for (std::size_t i = 0; i < l.size(); ++i) s += (i ? ", " : "") + json_quote(l[i]);
        return s + "]";
      }
    };
    out += std::visit(V{}, v);
  }
  return out + "}";
}

}  // namespace lbdem::scene
