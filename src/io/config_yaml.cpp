#include "a1slam/io/config_yaml.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <map>
#include <type_traits>
#include <vector>

#include "a1slam/io/atomic_file.hpp"

namespace a1slam::io {

namespace {

// Parses one scalar into a field of any of the config's types.
template <class T>
void parse_into(const std::string& text, T* field) {
  YAML::Node node = YAML::Load(text);
  if constexpr (std::is_enum_v<T>) {
    parse_setting(node.as<std::string>(), field);
  } else if constexpr (std::is_same_v<T, std::size_t>) {
    const auto value = node.as<long long>();
    if (value < 0) throw std::invalid_argument("must not be negative");
    *field = static_cast<std::size_t>(value);
  } else if constexpr (std::is_same_v<T, double>) {
    *field = node.as<double>();
    if (!std::isfinite(*field)) throw std::invalid_argument("must be a finite number");
  } else {
    *field = node.as<T>();
  }
}

template <class T>
std::string format_value(const T& value) {
  if constexpr (std::is_enum_v<T>)
    return to_string(value);
  else if constexpr (std::is_same_v<T, bool>)
    return value ? "true" : "false";
  else if constexpr (std::is_same_v<T, std::string>)
    return value;
  else if constexpr (std::is_same_v<T, double>)
    return fmt::format("{}", value);
  else
    return std::to_string(value);
}

std::vector<std::string> field_names() {
  SlamConfig config;
  std::vector<std::string> names;
  visit_fields(config,
               [&](std::string_view name, auto&, std::string_view) { names.emplace_back(name); });
  return names;
}

// Sets the field called `key` from `value`; false when there is no such field.
bool assign(SlamConfig* config, const std::string& key, const std::string& value) {
  bool found = false;
  visit_fields(*config, [&](std::string_view name, auto& field, std::string_view) {
    if (name != key) return;
    found = true;
    try {
      parse_into(value, &field);
    } catch (const YAML::Exception&) {
      throw std::invalid_argument("'" + value + "' is not a valid value");
    }
  });
  return found;
}

// The keys of a section, comma separated ("" when `section` is none).
std::string keys_of(const std::string& section) {
  std::string keys;
  for (const auto& name : field_names()) {
    if (name.rfind(section + ".", 0) == 0) keys += (keys.empty() ? "" : ", ") + name;
  }
  return keys;
}

std::string unknown_key_message(const std::string& key) {
  // A section given a value, or a typo: name the known keys of the same section.
  if (const std::string keys = keys_of(key); !keys.empty())
    return "'" + key + "' is a section, not a value: its keys (" + keys + ") go indented below it";
  const std::string section = key.substr(0, key.find('.'));
  const std::string hint = keys_of(section);
  return "unknown key '" + key + "'" +
         (hint.empty() ? "" : " (known in '" + section + "': " + hint + ")");
}

// Each key with the line it was first given on, so a second one is an error, not a silent
// override.
using SeenKeys = std::map<std::string, int>;

void apply_node(const YAML::Node& node, const std::string& prefix, const std::string& name,
                SlamConfig* config, SeenKeys* seen) {
  for (const auto& kv : node) {
    const int line = kv.first.Mark().line + 1;
    const std::string where = fmt::format("{}:{}: ", name, line);
    // YAML allows a map or a list as a key ("? a: 1"); a setting's name is always plain text.
    if (!kv.first.IsScalar()) throw InputError(where + "a key must be a plain name");
    const std::string key = prefix + kv.first.Scalar();
    if (const auto [first, fresh] = seen->emplace(key, line); !fresh)
      throw InputError(
          fmt::format("{}duplicate key '{}' (first on line {})", where, key, first->second));
    if (kv.second.IsMap()) {
      apply_node(kv.second, key + ".", name, config, seen);
      continue;
    }
    if (!kv.second.IsScalar()) throw InputError(where + "'" + key + "' must be a single value");
    try {
      if (!assign(config, key, kv.second.Scalar()))
        throw InputError(where + unknown_key_message(key));
    } catch (const std::invalid_argument& e) {
      throw InputError(where + key + ": " + e.what());
    }
  }
}

}  // namespace

void apply_config_yaml(const std::string& text, const std::string& name, SlamConfig* config) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(fmt::format("{}:{}: {}", name, e.mark.line + 1, e.msg));
  }
  if (root.IsNull()) return;
  if (!root.IsMap()) throw InputError(name + ": a config file is a YAML map of sections");
  SeenKeys seen;
  // The walk reads only plain keys and values; should yaml-cpp still refuse a node, the
  // error names the line rather than escaping as a library exception.
  try {
    apply_node(root, "", name, config, &seen);
  } catch (const YAML::Exception& e) {
    throw InputError(fmt::format("{}:{}: {}", name, e.mark.line + 1, e.msg));
  }
}

void load_config(const std::filesystem::path& path, SlamConfig* config) {
  apply_config_yaml(read_file(path), path.string(), config);
  try {
    config->validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(path.string() + ": " + e.what());
  }
}

void set_config_value(const std::string& assignment, SlamConfig* config) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError("--set " + assignment + ": expected section.key=value");
  const std::string key = assignment.substr(0, eq);
  try {
    if (!assign(config, key, assignment.substr(eq + 1)))
      throw InputError("--set: " + unknown_key_message(key));
  } catch (const std::invalid_argument& e) {
    throw InputError("--set " + key + ": " + e.what());
  }
}

std::string dump_config(const SlamConfig& config) {
  SlamConfig copy = config;
  std::string out =
      "# a1slam configuration: every setting with its value; a file needs only the ones it "
      "changes.\n";
  std::string section;
  visit_fields(copy, [&](std::string_view name, auto& field, std::string_view doc) {
    const auto dot = name.find('.');
    const std::string this_section =
        dot == std::string_view::npos ? "" : std::string(name.substr(0, dot));
    const std::string key(dot == std::string_view::npos ? name : name.substr(dot + 1));
    if (this_section != section) {
      section = this_section;
      out += "\n" + section + ":\n";
    }
    out +=
        fmt::format("{}{}: {}  # {}\n", section.empty() ? "" : "  ", key, format_value(field), doc);
  });
  return out;
}

}  // namespace a1slam::io
