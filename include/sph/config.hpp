// Strict configuration: a TOML document checked against a schema that the code
// declares. Knows nothing of SPH: the scene module declares the keys.
//
// Every key has a type, a default (or is required), an allowed range or list
// of choices, and a one-line description. Loading rejects unknown keys and
// tables (with a "did you mean" suggestion), wrong types and out-of-range
// values, naming the key, where it was (file:line) and what is allowed.
#pragma once

#include <toml++/toml.h>

#include <filesystem>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace sph {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class ValueType { integer, real, boolean, string, real_list, string_list };

// Real values must be finite, and no larger in size than this unless a key
// says otherwise: products of three such values (an energy, a signal speed
// squared) stay finite, so a value like 1e308 is refused as input instead of
// overflowing at the first step.
inline constexpr double kLargestReal = 1e100;

struct KeySpec {
  std::string path;  // "table.key"
  ValueType type;
  std::string default_text;  // TOML text of the default; empty = required
  std::string description;
  double minimum = -kLargestReal;
  double maximum = kLargestReal;
  bool minimum_exclusive = false;
  std::vector<std::string> choices = {};          // for strings and string lists
  std::optional<int> list_length = std::nullopt;  // for lists of fixed length
};

// Builders that keep schema tables readable.
KeySpec real_key(std::string path, double default_value, std::string description,
                 double minimum = -kLargestReal, double maximum = kLargestReal,
                 bool minimum_exclusive = false);
KeySpec positive_key(std::string path, double default_value, std::string description);
KeySpec integer_key(std::string path, long default_value, std::string description,
                    long minimum = std::numeric_limits<long>::min(),
                    long maximum = std::numeric_limits<long>::max());
KeySpec bool_key(std::string path, bool default_value, std::string description);
KeySpec string_key(std::string path, std::string default_value, std::string description,
                   std::vector<std::string> choices = {});
KeySpec required_string_key(std::string path, std::string description,
                            std::vector<std::string> choices = {});
KeySpec real_list_key(std::string path, std::string default_text, std::string description,
                      std::optional<int> length = std::nullopt);
KeySpec string_list_key(std::string path, std::string default_text, std::string description,
                        std::vector<std::string> choices = {});

using Schema = std::vector<KeySpec>;

// Parses TOML text (file name used in messages). Syntax errors become
// ConfigError with file:line:column.
toml::table parse_toml(std::string_view text, const std::string& source_name);
toml::table parse_toml_file(const std::filesystem::path& path);

// Applies `--set table.key=value` to a document before validation. The value
// is read as TOML; when it is not valid TOML and the key is a string key, it is
// taken as a bare string (so `--set kernel.name=quintic_spline` works).
void apply_override(toml::table& document, const std::string& assignment, const Schema& schema);

// Throws the ConfigError that validation gives for `value` under `spec`
// (nullptr: the key is missing), so that a caller can check one key first.
void check_key(const toml::node* value, const KeySpec& spec, const std::string& source_name);

class Config {
 public:
  Config() = default;
  // Validates `document` against `schema` and fills in the defaults.
  Config(const toml::table& document, const Schema& schema, std::string source_name);

  double real(const std::string& path) const;
  long integer(const std::string& path) const;
  bool boolean(const std::string& path) const;
  std::string string(const std::string& path) const;
  std::vector<double> real_list(const std::string& path) const;
  std::vector<std::string> string_list(const std::string& path) const;
  // A value as TOML text, for messages.
  std::string to_text(const std::string& path) const;
  // True when the scene (or an override) gave the key, not the default.
  bool given(const std::string& path) const;

  const toml::table& table() const { return resolved_; }
  // The resolved document as TOML text, keys sorted as in the schema.
  std::string to_toml() const;
  // "table.key" -> value text, for snapshot metadata.
  std::vector<std::pair<std::string, std::string>> flattened() const;

 private:
  const toml::node& node(const std::string& path) const;
  toml::table resolved_;
  std::vector<std::string> given_;
  std::vector<std::string> order_;
};

// Throws ConfigError naming `source` and both keys when a switch's floor
// exceeds its ceiling.
void require_floor_below_ceiling(const std::string& source, const std::string& floor_key,
                                 double floor, const std::string& ceiling_key, double ceiling);

// Levenshtein distance, for suggestions.
std::size_t edit_distance(std::string_view a, std::string_view b);
// The closest candidate to `word`, or empty when none is close.
std::string nearest(std::string_view word, const std::vector<std::string>& candidates);

}  // namespace sph
