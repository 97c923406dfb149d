// io/text_fields.hpp — splitting a text line into whitespace-separated fields and numbers,
// shared by the line-based readers (CARMEN, TUM, g2o, world files).
#pragma once

#include <charconv>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

#include "a1slam/io/atomic_file.hpp"

namespace a1slam::io {

class FieldCursor {
 public:
  explicit FieldCursor(std::string_view line) : rest_(line) { skip_space(); }

  bool done() const { return rest_.empty(); }
  bool empty() const { return rest_.empty(); }
  /// Next field; throws std::invalid_argument when there is none.
  std::string_view word() {
    if (rest_.empty()) throw std::invalid_argument("line ends early");
    std::size_t end = 0;
    while (end < rest_.size() && !is_space(rest_[end])) ++end;
    const std::string_view field = rest_.substr(0, end);
    rest_.remove_prefix(end);
    skip_space();
    return field;
  }
  /// Next field as a number ("nan" and "inf" allowed); throws std::invalid_argument otherwise.
  double number() {
    const std::string_view field = word();
    double value = 0.0;
    const auto [ptr, ec] = std::from_chars(field.data(), field.data() + field.size(), value);
    if (ec != std::errc() || ptr != field.data() + field.size()) {
      throw std::invalid_argument("not a number: '" + std::string(field.substr(0, 40)) + "'");
    }
    return value;
  }
  /// Next field as a count (a non-negative integer at most `limit`).
  std::size_t count(std::size_t limit) {
    const double value = number();
    // The range first: casting 1e90 to an integer is undefined (found by fuzzing).
    if (!(value >= 0.0 && value <= static_cast<double>(limit)) || value != std::floor(value)) {
      throw std::invalid_argument("bad count: " + std::to_string(value));
    }
    return static_cast<std::size_t>(value);
  }

 private:
  static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }
  void skip_space() {
    while (!rest_.empty() && is_space(rest_.front())) rest_.remove_prefix(1);
  }
  std::string_view rest_;
};

/// Calls f(fields) for each data line of `text`: blank lines and lines starting with '#' are
/// skipped. A std::invalid_argument thrown while a line is handled becomes an InputError
/// "name:line: what", so readers only say what is wrong, not where.
template <class F>
void for_each_data_line(const std::string& text, const std::string& name, F f) {
  std::istringstream lines(text);
  std::string line;
  std::size_t number = 0;
  while (std::getline(lines, line)) {
    ++number;
    FieldCursor fields(line);
    if (fields.empty() || line.front() == '#') continue;
    try {
      f(fields);
    } catch (const std::invalid_argument& e) {
      throw InputError(name + ":" + std::to_string(number) + ": " + e.what());
    }
  }
}

}  // namespace a1slam::io
