#include "a1slam/io/scan_records.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <sstream>

#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/text_fields.hpp"

namespace a1slam::io {

namespace {

constexpr Anchor kAnchors[] = {Anchor::none, Anchor::prediction, Anchor::correlative,
                               Anchor::yaw_search};

Anchor anchor_named(std::string_view name) {
  for (const Anchor a : kAnchors) {
    if (name == to_string(a)) return a;
  }
  throw std::invalid_argument("unknown anchor '" + std::string(name.substr(0, 40)) + "'");
}

bool flag(FieldCursor& fields) {
  const std::string_view word = fields.word();
  if (word != "0" && word != "1")
    throw std::invalid_argument("expected 0 or 1, found '" + std::string(word.substr(0, 40)) + "'");
  return word == "1";
}

std::uint32_t count(FieldCursor& fields) {
  return static_cast<std::uint32_t>(fields.count(std::numeric_limits<std::uint32_t>::max()));
}

double finite_at_least_zero(FieldCursor& fields) {
  const double v = fields.number();
  if (!std::isfinite(v) || v < 0.0)
    throw std::invalid_argument(fmt::format("expected a finite value >= 0, found {}", v));
  return v;
}

}  // namespace

const std::vector<std::string>& scan_record_columns() {
  static const std::vector<std::string> columns{"scan",
                                                "time",
                                                "anchor",
                                                "keyframe",
                                                "motion_only",
                                                "turn_hypothesis",
                                                "registrations",
                                                "factors",
                                                "gicp_iterations",
                                                "fitness_m",
                                                "loop_closures",
                                                "preprocess_us",
                                                "registration_us",
                                                "solve_us",
                                                "total_us"};
  return columns;
}

std::string format_scan_records(const std::vector<ScanRecord>& records) {
  std::string out = fmt::format("{}\n", fmt::join(scan_record_columns(), "\t"));
  for (std::size_t i = 0; i < records.size(); ++i) {
    const ScanRecord& r = records[i];
    fmt::format_to(
        std::back_inserter(out),
        "{}\t{:.6f}\t{}\t{:d}\t{:d}\t{:d}\t{}\t{}\t{}\t{:.6g}\t{}\t{:.1f}\t{:.1f}\t{:.1f}"
        "\t{:.1f}\n",
        i, r.time, to_string(r.anchor), r.keyframe, r.motion_only, r.turn_hypothesis,
        r.registrations, r.factors, r.iterations, r.fitness, r.loop_closures, r.timings.preprocess,
        r.timings.registration, r.timings.solve, r.timings.total);
  }
  return out;
}

void write_scan_records(const std::filesystem::path& path, const std::vector<ScanRecord>& records) {
  write_file_atomic(path, format_scan_records(records));
}

std::vector<ScanRecord> parse_scan_records(const std::string& text, const std::string& name) {
  const std::size_t header_end = text.find('\n');
  std::string header = text.substr(0, header_end);
  if (!header.empty() && header.back() == '\r') header.pop_back();
  if (header != fmt::format("{}", fmt::join(scan_record_columns(), "\t"))) {
    throw InputError(name + ":1: not the header of an a1slam scans.tsv (columns " +
                     fmt::format("{}", fmt::join(scan_record_columns(), ", ")) + ")");
  }
  std::vector<ScanRecord> records;
  // The header counts as line 1: a blank first line keeps the data's line numbers true.
  std::string data = "\n";
  if (header_end != std::string::npos) data.append(text, header_end + 1);
  for_each_data_line(data, name, [&](FieldCursor& fields) {
    if (fields.count(std::numeric_limits<std::uint32_t>::max()) != records.size())
      throw std::invalid_argument(fmt::format("expected scan {}", records.size()));
    ScanRecord r;
    r.time = fields.number();
    if (!std::isfinite(r.time)) throw std::invalid_argument("non-finite time");
    if (!records.empty() && r.time < records.back().time) {
      throw std::invalid_argument(
          fmt::format("time {} is before the previous {}", r.time, records.back().time));
    }
    r.anchor = anchor_named(fields.word());
    r.keyframe = flag(fields);
    r.motion_only = flag(fields);
    r.turn_hypothesis = flag(fields);
    r.registrations = count(fields);
    r.factors = count(fields);
    r.iterations = count(fields);
    r.fitness = finite_at_least_zero(fields);
    r.loop_closures = count(fields);
    r.timings.preprocess = finite_at_least_zero(fields);
    r.timings.registration = finite_at_least_zero(fields);
    r.timings.solve = finite_at_least_zero(fields);
    r.timings.total = finite_at_least_zero(fields);
    if (!fields.done()) throw std::invalid_argument("more fields than the header names");
    records.push_back(r);
  });
  return records;
}

std::vector<ScanRecord> read_scan_records(const std::filesystem::path& path) {
  return parse_scan_records(read_file(path), path.string());
}

}  // namespace a1slam::io
