// io/config_yaml.hpp — SlamConfig from YAML and back. YAML only overrides the defaults of
// the structs; an unknown key or a value of the wrong type is an InputError naming the file,
// line and key.
#pragma once

#include <filesystem>
#include <string>

#include "a1slam/config.hpp"

namespace a1slam::io {

/// Applies the settings in YAML `text` (`name` for messages) on top of `config`.
void apply_config_yaml(const std::string& text, const std::string& name, SlamConfig* config);
/// Reads a YAML config file over `config`, then validates the result.
void load_config(const std::filesystem::path& path, SlamConfig* config);
/// Sets one field from "section.key=value" (the CLI's --set); InputError when unknown or bad.
void set_config_value(const std::string& assignment, SlamConfig* config);
/// Every field with its value and documentation, as YAML that load_config reads back.
std::string dump_config(const SlamConfig& config);

}  // namespace a1slam::io
