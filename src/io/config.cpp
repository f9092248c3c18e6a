#include "sph/config.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace sph {

namespace {

std::string type_name(ValueType type) {
  switch (type) {
    case ValueType::integer:
      return "an integer";
    case ValueType::real:
      return "a number";
    case ValueType::boolean:
      return "true or false";
    case ValueType::string:
      return "a string";
    case ValueType::real_list:
      return "a list of numbers";
    case ValueType::string_list:
      return "a list of strings";
  }
  return "?";
}

std::string where(const toml::source_region& region, const std::string& fallback) {
  std::ostringstream out;
  const std::string file = region.path ? *region.path : fallback;
  out << file;
  if (region.begin.line > 0) out << ':' << region.begin.line;
  return out.str();
}

std::string join(const std::vector<std::string>& words, const char* separator = ", ") {
  std::string out;
  for (std::size_t i = 0; i < words.size(); ++i) out += (i ? separator : "") + words[i];
  return out;
}

// The shortest text that reads back as the same double, so that a default of
// 1e-6 prints as "1e-06" rather than "9.9999999999999995e-07".
std::string format_number(double x) {
  std::ostringstream out;
  for (int digits = 1; digits <= 17; ++digits) {
    out.str("");
    out.precision(digits);
    out << x;
    if (!std::isfinite(x) || std::strtod(out.str().c_str(), nullptr) == x) break;
  }
  return out.str();
}

// A value as TOML text; a string at the top may be left unquoted (for
// snapshot metadata), strings inside lists are always quoted.
std::string value_text(const toml::node& value, bool quote_strings) {
  if (const auto* s = value.as_string()) {
    if (!quote_strings) return s->get();
    std::string out = "\"";
    for (const char c : s->get()) {
      if (c == '"' || c == '\\') {
        out += '\\';
        out += c;
      } else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
        char escape[8];
        std::snprintf(escape, sizeof escape, "\\u%04x", static_cast<unsigned>(c));
        out += escape;
      } else {
        out += c;
      }
    }
    return out + "\"";
  }
  if (const auto* x = value.as_floating_point()) {
    const double v = x->get();
    if (std::isnan(v)) return "nan";
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    std::string text = format_number(v);
    if (text.find_first_of(".e") == std::string::npos) text += ".0";
    return text;
  }
  if (const auto* i = value.as_integer()) return std::to_string(i->get());
  if (const auto* b = value.as_boolean()) return b->get() ? "true" : "false";
  if (const auto* list = value.as_array()) {
    std::string out = "[";
    for (std::size_t k = 0; k < list->size(); ++k)
      out += (k ? ", " : "") + value_text(*list->get(k), true);
    return out + "]";
  }
  std::ostringstream out;
  value.visit([&](auto&& v) { out << v; });
  return out.str();
}

// What a wrong-typed value is, for messages: its text and its TOML type.
std::string describe(const toml::node& value) {
  const char* kind = value.is_string()           ? "a string"
                     : value.is_integer()        ? "an integer"
                     : value.is_floating_point() ? "a number"
                     : value.is_boolean()        ? "a boolean"
                     : value.is_array()          ? "a list"
                     : value.is_table()          ? "a table"
                                                 : "a date or time";
  if (value.is_table()) return kind;
  return value_text(value, true) + " (" + kind + ")";
}

std::string allowed_range(const KeySpec& spec) {
  std::ostringstream out;
  const bool has_min = std::isfinite(spec.minimum), has_max = std::isfinite(spec.maximum);
  if (has_min && has_max)
    out << (spec.minimum_exclusive ? "greater than " : "at least ") << format_number(spec.minimum)
        << " and at most " << format_number(spec.maximum);
  else if (has_min)
    out << (spec.minimum_exclusive ? "greater than " : "at least ") << format_number(spec.minimum);
  else if (has_max)
    out << "at most " << format_number(spec.maximum);
  return out.str();
}

const KeySpec* find_spec(const Schema& schema, const std::string& path) {
  for (const auto& spec : schema)
    if (spec.path == path) return &spec;
  return nullptr;
}

bool is_table_prefix(const Schema& schema, const std::string& path) {
  const std::string prefix = path + ".";
  return std::any_of(schema.begin(), schema.end(),
                     [&](const KeySpec& s) { return s.path.rfind(prefix, 0) == 0; });
}

std::vector<std::string> known_paths(const Schema& schema) {
  std::vector<std::string> paths;
  for (const auto& spec : schema) paths.push_back(spec.path);
  return paths;
}

// "problem", "effects", "effects.artificial_viscosity", ...: the tables that
// hold the schema's keys, in schema order.
std::vector<std::string> known_tables(const Schema& schema) {
  std::vector<std::string> tables;
  for (const auto& spec : schema)
    for (auto dot = spec.path.find('.'); dot != std::string::npos;
         dot = spec.path.find('.', dot + 1)) {
      const std::string table = spec.path.substr(0, dot);
      if (std::find(tables.begin(), tables.end(), table) == tables.end()) tables.push_back(table);
    }
  return tables;
}

// A number as a double. toml++'s value<double>() refuses an integer beyond
// 2^53 (it cannot be exact) and returned nullopt, which surfaced as "bad
// optional access"; a key of type real takes the nearest double instead.
double number_of(const toml::node& value) {
  if (const auto* i = value.as_integer()) return static_cast<double>(i->get());
  return value.as_floating_point()->get();
}

// Checks one value against its spec; returns an error message or "".
std::string check_value(const toml::node& value, const KeySpec& spec) {
  auto in_range = [&](double x) {
    if (std::isnan(x)) return false;
    if (spec.minimum_exclusive ? !(x > spec.minimum) : !(x >= spec.minimum)) return false;
    return x <= spec.maximum;
  };
  auto check_choice = [&](const std::string& s) -> std::string {
    if (spec.choices.empty() ||
        std::find(spec.choices.begin(), spec.choices.end(), s) != spec.choices.end())
      return "";
    std::string message = "'" + s + "', which is not allowed; choose one of: " + join(spec.choices);
    const std::string close = nearest(s, spec.choices);
    if (!close.empty()) message += " (did you mean '" + close + "'?)";
    return message;
  };
  const std::string wrong_type = "is " + describe(value) + " but must be " + type_name(spec.type);
  switch (spec.type) {
    case ValueType::integer: {
      if (!value.is_integer()) return wrong_type;
      const std::int64_t i = value.as_integer()->get();
      if (!in_range(static_cast<double>(i)))
        return "is " + std::to_string(i) + " but must be " + allowed_range(spec);
      return "";
    }
    case ValueType::real: {
      if (!value.is_number()) return wrong_type;
      const double x = number_of(value);
      if (!std::isfinite(x))
        return "is " + format_number(x) + " but must be a finite number" +
               (allowed_range(spec).empty() ? "" : ", " + allowed_range(spec));
      if (!in_range(x)) return "is " + format_number(x) + " but must be " + allowed_range(spec);
      return "";
    }
    case ValueType::boolean:
      return value.is_boolean() ? "" : wrong_type;
    case ValueType::string: {
      if (!value.is_string()) return wrong_type;
      const std::string problem = check_choice(value.as_string()->get());
      return problem.empty() ? "" : "is " + problem;
    }
    case ValueType::real_list: {
      const toml::array* list = value.as_array();
      if (!list) return wrong_type;
      if (spec.list_length && static_cast<int>(list->size()) != *spec.list_length)
        return "is " + value_text(value, true) + " but must have exactly " +
               std::to_string(*spec.list_length) + " entries";
      for (const auto& entry : *list) {
        if (!entry.is_number())
          return "has entry " + describe(entry) + " but must be " + type_name(spec.type);
        const double x = number_of(entry);
        if (!std::isfinite(x))
          return "has entry " + format_number(x) + " but entries must be finite numbers";
        if (!in_range(x))
          return "has entry " + format_number(x) + " but entries must be " + allowed_range(spec);
      }
      return "";
    }
    case ValueType::string_list: {
      const toml::array* list = value.as_array();
      if (!list) return wrong_type;
      for (const auto& entry : *list) {
        if (!entry.is_string())
          return "has entry " + describe(entry) + " but must be " + type_name(spec.type);
        std::string problem = check_choice(entry.as_string()->get());
        if (!problem.empty()) return "has entry " + problem;
      }
      return "";
    }
  }
  return "";
}

// Inserts `value` at dotted `path`, creating tables on the way.
void insert_at(toml::table& root, const std::string& path, toml::node&& value) {
  toml::table* table = &root;
  std::size_t start = 0;
  for (std::size_t dot; (dot = path.find('.', start)) != std::string::npos; start = dot + 1) {
    const std::string part = path.substr(start, dot - start);
    if (!table->contains(part)) table->insert(part, toml::table{});
    table = (*table)[part].as_table();
  }
  table->insert_or_assign(path.substr(start), std::move(value));
}

void walk(const toml::table& table, const std::string& prefix, const Schema& schema,
          const std::string& source, std::vector<std::string>& seen) {
  for (auto&& [key, value] : table) {
    const std::string path =
        prefix.empty() ? std::string(key.str()) : prefix + "." + std::string(key.str());
    const KeySpec* spec = find_spec(schema, path);
    if (value.is_table() && !spec) {
      if (!is_table_prefix(schema, path)) {
        std::string message = where(key.source(), source) + ": unknown table [" + path + "]";
        const std::string close = nearest(path, known_tables(schema));
        if (!close.empty()) message += " (did you mean [" + close + "]?)";
        throw ConfigError(message);
      }
      walk(*value.as_table(), path, schema, source, seen);
      continue;
    }
    if (!spec && is_table_prefix(schema, path))
      throw ConfigError(where(key.source(), source) + ": '" + path + "' is " + describe(value) +
                        " but must be the table [" + path + "]");
    if (!spec) {
      std::string message = where(key.source(), source) + ": unknown key '" + path + "'";
      const std::string close = nearest(path, known_paths(schema));
      if (!close.empty()) message += " (did you mean '" + close + "'?)";
      throw ConfigError(message);
    }
    check_key(&value, *spec, source);
    seen.push_back(path);
  }
}

}  // namespace

KeySpec real_key(std::string path, double default_value, std::string description, double minimum,
                 double maximum, bool minimum_exclusive) {
  KeySpec spec{std::move(path),
               ValueType::real,
               format_number(default_value),
               std::move(description),
               minimum,
               maximum,
               minimum_exclusive,
               {},
               {}};
  if (spec.default_text.find_first_of(".einf") == std::string::npos) spec.default_text += ".0";
  return spec;
}

KeySpec positive_key(std::string path, double default_value, std::string description) {
  return real_key(std::move(path), default_value, std::move(description), 0.0, kLargestReal, true);
}

KeySpec integer_key(std::string path, long default_value, std::string description, long minimum,
                    long maximum) {
  return {std::move(path),
          ValueType::integer,
          std::to_string(default_value),
          std::move(description),
          static_cast<double>(minimum),
          static_cast<double>(maximum),
          false,
          {},
          {}};
}

KeySpec bool_key(std::string path, bool default_value, std::string description) {
  return {std::move(path), ValueType::boolean, default_value ? "true" : "false",
          std::move(description)};
}

KeySpec string_key(std::string path, std::string default_value, std::string description,
                   std::vector<std::string> choices) {
  KeySpec spec{std::move(path), ValueType::string, "\"" + default_value + "\"",
               std::move(description)};
  spec.choices = std::move(choices);
  return spec;
}

KeySpec required_string_key(std::string path, std::string description,
                            std::vector<std::string> choices) {
  KeySpec spec{std::move(path), ValueType::string, "", std::move(description)};
  spec.choices = std::move(choices);
  return spec;
}

KeySpec real_list_key(std::string path, std::string default_text, std::string description,
                      std::optional<int> length) {
  KeySpec spec{std::move(path), ValueType::real_list, std::move(default_text),
               std::move(description)};
  spec.list_length = length;
  return spec;
}

KeySpec string_list_key(std::string path, std::string default_text, std::string description,
                        std::vector<std::string> choices) {
  KeySpec spec{std::move(path), ValueType::string_list, std::move(default_text),
               std::move(description)};
  spec.choices = std::move(choices);
  return spec;
}

namespace {

// toml++ parses nested tables and arrays by recursion, so a 100 KB file of
// 50,000 nested headers overflowed the stack (SIGSEGV, nothing printed). This
// scan measures the nesting before toml++ sees the text: the dotted parts of
// keys and table headers, plus the arrays and inline tables around them. It
// follows TOML's strings and comments, so dots and brackets inside them do
// not count. It returns the line where the nesting first passes `limit`, or 0.
std::size_t line_nested_beyond(std::string_view text, std::size_t limit) {
  // Per open bracket: the depth of its contents, and whether keys appear in
  // it (an inline table) or only values (an array or a table header).
  struct Open {
    std::size_t depth;
    bool keys;
  };
  std::vector<Open> open;
  std::size_t line = 1, dots = 0;
  bool in_key = true;  // before '=' on a key line, or inside a header
  auto base = [&] { return open.empty() ? std::size_t{0} : open.back().depth; };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      if (open.empty()) in_key = true, dots = 0;
      continue;
    }
    if (c == '#') {
      while (i + 1 < text.size() && text[i + 1] != '\n') ++i;
      continue;
    }
    if (c == '"' || c == '\'') {
      const bool multi = text.compare(i, 3, std::string(3, c)) == 0;
      const std::string_view close = multi ? std::string_view(&text[i], 3) : text.substr(i, 1);
      for (i += close.size(); i < text.size(); ++i) {
        if (c == '"' && text[i] == '\\') {
          ++i;
          if (i < text.size() && text[i] == '\n') ++line;
          continue;
        }
        if (text[i] == '\n') ++line;
        if (text.compare(i, close.size(), close) == 0) break;
      }
      if (multi) i += 2;
      continue;
    }
    if (in_key && c == '.') {
      if (base() + ++dots + 1 > limit) return line;
      continue;
    }
    if (c == '=' && (open.empty() || open.back().keys)) {
      in_key = false;
      continue;
    }
    if (c == '[' || c == '{') {
      // A header's brackets hold a key; a value's brackets add a level.
      const bool header = open.empty() && in_key;
      const std::size_t depth = base() + (header ? 0 : dots + 1);
      if (depth + 1 > limit) return line;
      open.push_back({depth, c == '{'});
      in_key = c == '{' || header;
      if (!header) dots = 0;
      continue;
    }
    if ((c == ']' || c == '}') && !open.empty()) {
      open.pop_back();
      continue;
    }
    if (c == ',' && !open.empty() && open.back().keys) in_key = true, dots = 0;
  }
  return 0;
}

// Scenes nest three levels ([effects.artificial_viscosity] alpha); the
// limits leave room for any real scene and stop a hostile file early.
constexpr std::size_t kMaxNesting = 16;
constexpr std::size_t kMaxSceneBytes = 1 << 20;

void check_size_and_nesting(std::string_view text, const std::string& source_name) {
  if (text.size() > kMaxSceneBytes)
    throw ConfigError(source_name + ": the scene is " + std::to_string(text.size()) +
                      " bytes; a scene may have at most " + std::to_string(kMaxSceneBytes));
  if (const std::size_t line = line_nested_beyond(text, kMaxNesting))
    throw ConfigError(source_name + ":" + std::to_string(line) +
                      ": tables, keys and lists nest more than " + std::to_string(kMaxNesting) +
                      " levels deep; a scene needs at most 3 (as in "
                      "[effects.artificial_viscosity] alpha = 1.0)");
}

}  // namespace

toml::table parse_toml(std::string_view text, const std::string& source_name) {
  check_size_and_nesting(text, source_name);
  try {
    return toml::parse(text, source_name);
  } catch (const toml::parse_error& error) {
    std::ostringstream out;
    out << source_name << ':' << error.source().begin.line << ':' << error.source().begin.column
        << ": TOML syntax error: " << error.description();
    throw ConfigError(out.str());
  }
}

toml::table parse_toml_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path.string() + ": cannot open the scene file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return parse_toml(buffer.str(), path.string());
}

void apply_override(toml::table& document, const std::string& assignment, const Schema& schema) {
  // TOML reads a line break as the end of the value, which dropped the rest
  // of the value silently; and a message quoting it would span lines.
  const auto line_break = assignment.find_first_of(std::string("\n\r\0", 3));
  const auto equals = assignment.find('=');
  if (line_break != std::string::npos) {
    if (equals == std::string::npos || line_break < equals)
      throw ConfigError(
          "--set: the key contains a line break or NUL character; give "
          "table.key=value on one line");
    throw ConfigError("--set " + assignment.substr(0, equals) +
                      ": the value contains a line break or NUL character; give the value on "
                      "one line");
  }
  if (equals == std::string::npos || equals == 0)
    throw ConfigError("--set '" + assignment + "': expected table.key=value");
  const std::string path = assignment.substr(0, equals);
  const std::string text = assignment.substr(equals + 1);
  const KeySpec* spec = find_spec(schema, path);
  if (!spec) {
    std::string message = "--set: unknown key '" + path + "'";
    const std::string close = nearest(path, known_paths(schema));
    if (!close.empty()) message += " (did you mean '" + close + "'?)";
    throw ConfigError(message);
  }
  toml::table parsed;
  check_size_and_nesting(text, "--set " + path);
  try {
    parsed = toml::parse("value = " + text);
  } catch (const toml::parse_error&) {
    if (spec->type != ValueType::string)
      throw ConfigError("--set " + path + ": '" + text + "' is not " + type_name(spec->type));
  }
  // A string key takes any text that is not a quoted TOML string as it stands,
  // so `--set problem.description=2024` is the string "2024".
  if (spec->type == ValueType::string && !(parsed.get("value") && parsed.get("value")->is_string()))
    parsed.insert_or_assign("value", text);
  toml::node* value = parsed.get("value");
  const std::string problem = check_value(*value, *spec);
  if (!problem.empty()) throw ConfigError("--set: key '" + path + "' " + problem);
  insert_at(document, path, std::move(*value));
}

void check_key(const toml::node* value, const KeySpec& spec, const std::string& source_name) {
  if (!value) {
    if (!spec.default_text.empty()) return;
    std::string message =
        source_name + ": required key '" + spec.path + "' is missing (" + spec.description + ")";
    if (!spec.choices.empty()) message += "; choose one of: " + join(spec.choices);
    throw ConfigError(message);
  }
  const std::string problem = check_value(*value, spec);
  if (!problem.empty())
    throw ConfigError(where(value->source(), source_name) + ": key '" + spec.path + "' " + problem);
}

Config::Config(const toml::table& document, const Schema& schema, std::string source_name) {
  walk(document, "", schema, source_name, given_);
  for (const auto& spec : schema) {
    order_.push_back(spec.path);
    const toml::node* given = document.at_path(spec.path).node();
    if (given) {
      // Copy the node with its type.
      toml::table holder;
      holder.insert("v", *given);
      insert_at(resolved_, spec.path, std::move(*holder.get("v")));
      continue;
    }
    check_key(nullptr, spec, source_name);
    toml::table holder = toml::parse("v = " + spec.default_text);
    insert_at(resolved_, spec.path, std::move(*holder.get("v")));
  }
}

const toml::node& Config::node(const std::string& path) const {
  const toml::node* found = resolved_.at_path(path).node();
  if (!found) throw std::logic_error("configuration has no key '" + path + "' in its schema");
  return *found;
}

double Config::real(const std::string& path) const {
  return number_of(node(path));
}
long Config::integer(const std::string& path) const {
  return static_cast<long>(node(path).value<std::int64_t>().value());
}
bool Config::boolean(const std::string& path) const {
  return node(path).value<bool>().value();
}
std::string Config::string(const std::string& path) const {
  return node(path).value<std::string>().value();
}
std::vector<double> Config::real_list(const std::string& path) const {
  std::vector<double> out;
  for (const auto& entry : *node(path).as_array()) out.push_back(number_of(entry));
  return out;
}
std::vector<std::string> Config::string_list(const std::string& path) const {
  std::vector<std::string> out;
  for (const auto& entry : *node(path).as_array())
    out.push_back(entry.value<std::string>().value());
  return out;
}
std::string Config::to_text(const std::string& path) const {
  return value_text(node(path), true);
}
bool Config::given(const std::string& path) const {
  return std::find(given_.begin(), given_.end(), path) != given_.end();
}

std::string Config::to_toml() const {
  // Tables in the order their first key appears in the schema, keys in schema
  // order; a table's keys are gathered even when the schema splits them (the
  // generator's problem.* keys come after the common ones).
  std::vector<std::string> tables;
  auto table_of = [](const std::string& path) {
    const auto dot = path.rfind('.');
    return dot == std::string::npos ? std::string{} : path.substr(0, dot);
  };
  for (const auto& path : order_)
    if (std::find(tables.begin(), tables.end(), table_of(path)) == tables.end())
      tables.push_back(table_of(path));
  // Keys outside any table must come before the first [table] header.
  std::stable_partition(tables.begin(), tables.end(), [](const auto& t) { return t.empty(); });
  std::ostringstream out;
  bool first = true;
  for (const auto& table : tables) {
    if (!table.empty()) out << (first ? "" : "\n") << '[' << table << "]\n";
    first = false;
    for (const auto& path : order_)
      if (table_of(path) == table)
        out << path.substr(table.empty() ? 0 : table.size() + 1) << " = "
            << value_text(node(path), true) << '\n';
  }
  return out.str();
}

std::vector<std::pair<std::string, std::string>> Config::flattened() const {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& path : order_) {
    out.emplace_back(path, value_text(node(path), false));
  }
  return out;
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

std::string nearest(std::string_view word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_distance = std::numeric_limits<std::size_t>::max();
  for (const auto& candidate : candidates) {
    // Compare against the whole path and against its last component.
    std::size_t d = edit_distance(word, candidate);
    const auto dot = candidate.rfind('.');
    const auto word_dot = word.rfind('.');
    if (dot != std::string::npos && word_dot != std::string::npos)
      d = std::min(d, edit_distance(word.substr(word_dot + 1), candidate.substr(dot + 1)) +
                          (word.substr(0, word_dot) == candidate.substr(0, dot) ? 0 : 2));
    if (d < best_distance) {
      best_distance = d;
      best = candidate;
    }
  }
  const std::size_t limit = std::max<std::size_t>(2, word.size() / 3);
  return best_distance <= limit ? best : "";
}

void require_floor_below_ceiling(const std::string& source, const std::string& floor_key,
                                 double floor, const std::string& ceiling_key, double ceiling) {
  if (floor > ceiling)
    throw ConfigError(source + ": " + floor_key + " (" + std::to_string(floor) +
                      ") must not exceed " + ceiling_key + " (" + std::to_string(ceiling) + ")");
}

}  // namespace sph
