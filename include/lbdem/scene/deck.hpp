// Strict TOML decks: every key is declared once in a Schema (type, unit, default, range, doc);
// a Deck is a parsed, validated and default-filled input. Unknown keys, wrong types, missing
// required keys and out-of-range values are DeckErrors that name the key and its line.
#pragma once
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace lbdem::scene {

enum class ValueType { kReal, kInt, kBool, kString, kRealList, kStringList };

using Value = std::variant<std::monostate, double, long long, bool, std::string,
                           std::vector<double>, std::vector<std::string>>;

struct KeySpec {
  std::string key;  ///< fully qualified: "fluid.tau"
  ValueType type = ValueType::kReal;
  std::string unit;  ///< SI unit, "-" for dimensionless
  std::string doc;
  Value fallback;            ///< default; monostate = none
  std::string fallback_doc;  ///< how the default is derived when it is not a constant
  bool required = false;
  std::optional<double> min, max;  ///< numeric range (list elements too)
  bool min_exclusive = false, max_exclusive = false;
  std::vector<std::string> choices;  ///< allowed strings (list elements too)
  std::size_t min_len = 0, max_len = static_cast<std::size_t>(-1);  ///< list lengths
  bool integer_text = false;  ///< a string key that also takes an integer (as its decimal text)
};

struct TableSpec {
  std::string name;  ///< "fluid", "particles.contact"
  std::string doc;
  bool optional = true;  ///< optional tables switch a module on by being present
};

class Schema;

/// Fluent builder returned by Schema::real() etc.
class KeyBuilder {
 public:
  explicit KeyBuilder(KeySpec& s) : s_(s) {}
  KeyBuilder& fallback(Value v) {
    s_.fallback = std::move(v);
    return *this;
  }
  /// Default that is derived from other keys at run time (documented, not stored).
  KeyBuilder& derived_default(std::string how) {
    s_.fallback_doc = std::move(how);
    return *this;
  }
  KeyBuilder& required() {
    s_.required = true;
    return *this;
  }
  KeyBuilder& range(double lo, double hi) {
    s_.min = lo;
    s_.max = hi;
    return *this;
  }
  KeyBuilder& above(double lo) {  ///< strictly greater than lo
    s_.min = lo;
    s_.min_exclusive = true;
    return *this;
  }
  KeyBuilder& at_least(double lo) {
    s_.min = lo;
    return *this;
  }
  KeyBuilder& below(double hi) {  ///< strictly less than hi
    s_.max = hi;
    s_.max_exclusive = true;
    return *this;
  }
  KeyBuilder& at_most(double hi) {
    s_.max = hi;
    return *this;
  }
  KeyBuilder& choices(std::vector<std::string> c) {
    s_.choices = std::move(c);
    return *this;
  }
  /// A string key ("auto" or a count) that also takes a TOML integer: interval = 4.
  KeyBuilder& or_integer() {
    s_.integer_text = true;
    return *this;
  }
  KeyBuilder& length(std::size_t lo, std::size_t hi) {
    s_.min_len = lo;
    s_.max_len = hi;
    return *this;
  }

 private:
  KeySpec& s_;
};

class Schema {
 public:
  /// Declare a table. Non-optional tables are always resolved (defaults filled).
  Schema& table(std::string name, std::string doc, bool optional = true);
  /// A table whose module was left out of this build: a deck that names it gets `why`.
  Schema& disabled_table(std::string name, std::string why);
  /// Why a table is disabled, or nullptr.
  const std::string* disabled(std::string_view name) const;
  KeyBuilder real(const std::string& key, std::string unit, std::string doc);
  KeyBuilder integer(const std::string& key, std::string unit, std::string doc);
  KeyBuilder boolean(const std::string& key, std::string doc);
  KeyBuilder string(const std::string& key, std::string doc);
  KeyBuilder reals(const std::string& key, std::string unit, std::string doc);
  KeyBuilder strings(const std::string& key, std::string doc);

  const KeySpec* find_key(std::string_view key) const;
  const TableSpec* find_table(std::string_view name) const;
  const std::vector<KeySpec>& keys() const { return keys_; }
  const std::vector<TableSpec>& tables() const { return tables_; }
  /// Closest declared key or table name (for "did you mean").
  std::string suggest(std::string_view unknown) const;
  /// The reference of every key, as Markdown (docs/deck.md is generated from this).
  std::string markdown() const;

 private:
  KeyBuilder add(const std::string& key, ValueType t, std::string unit, std::string doc);
  std::vector<TableSpec> tables_;
  std::vector<std::pair<std::string, std::string>> disabled_;
  std::vector<KeySpec> keys_;  // stable addresses not needed: builders are used immediately
};

class Deck {
 public:
  /// Parse and validate. `overrides` are "key=value" strings (value in TOML syntax; a bare
  /// word is taken as a string). Throws DeckError.
  static Deck from_file(const std::filesystem::path& path, const Schema& schema,
                        const std::vector<std::string>& overrides = {});
  static Deck from_string(std::string_view toml, const Schema& schema,
                          const std::vector<std::string>& overrides = {},
                          std::string source = "<string>");

  /// Is this table in the deck (i.e. is the module switched on)?
  bool has(std::string_view table) const;
  /// Was this key given explicitly (deck or --set), rather than defaulted?
  bool given(std::string_view key) const;
  /// Does the key have a value (given or defaulted)?
  bool has_value(std::string_view key) const;
  /// Two keys that say one thing (simulation.end_time / simulation.steps): which of {a, b}
  /// is in effect. Both given in the deck (or both by --set) is a conflict, reported on b; a
  /// --set of one replaces the other from the deck. Neither given: {false, false}.
  std::pair<bool, bool> either(std::string_view a, std::string_view b) const;

  double real(std::string_view key) const;
  long long integer(std::string_view key) const;
  bool boolean(std::string_view key) const;
  const std::string& string(std::string_view key) const;
  const std::vector<double>& reals(std::string_view key) const;
  const std::vector<std::string>& strings(std::string_view key) const;

  /// "deck.toml:12", "--set", or "default".
  std::string where(std::string_view key) const;
  /// Throw a DeckError naming the key, its origin and `message`.
  [[noreturn]] void fail(std::string_view key, const std::string& message) const;

  const std::filesystem::path& source() const { return source_; }
  const Schema& schema() const { return *schema_; }
  /// The resolved deck (given + defaults) as TOML and as a JSON object.
  std::string to_toml() const;
  std::string to_json() const;

 private:
  const Value& get(std::string_view key, ValueType t) const;
  const Schema* schema_ = nullptr;
  std::filesystem::path source_;
  std::map<std::string, Value, std::less<>> values_;
  std::map<std::string, std::string, std::less<>> where_;
  std::vector<std::string> present_tables_;
  /// Deck keys replaced by a --set of the other key of their either() pair (left out of the
  /// resolved deck, which must read back as the same run).
  mutable std::vector<std::string> superseded_;
};

/// Quote a string for JSON output (shared by run.json, bench --json, Deck::to_json).
std::string json_quote(std::string_view s);
/// Format a double for JSON/TOML round-trip (shortest exact representation).
std::string json_number(double v);

}  // namespace lbdem::scene
