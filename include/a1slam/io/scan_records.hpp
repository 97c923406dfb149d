// io/scan_records.hpp — scans.tsv: one line per used scan of a run (its time, how it was
// registered, what it cost), the table the run report plots and users load into pandas or a
// spreadsheet. Tab-separated, a header line naming the columns first.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "a1slam/pipeline.hpp"

namespace a1slam::io {

/// The header line's columns, in order.
const std::vector<std::string>& scan_record_columns();

std::string format_scan_records(const std::vector<ScanRecord>& records);
/// Writes atomically.
void write_scan_records(const std::filesystem::path& path, const std::vector<ScanRecord>& records);
/// Parses the text of a scans.tsv; `name` is used in errors ("name:line: ..."). Throws
/// InputError on a wrong header, a malformed line or times that go back.
std::vector<ScanRecord> parse_scan_records(const std::string& text, const std::string& name);
std::vector<ScanRecord> read_scan_records(const std::filesystem::path& path);

}  // namespace a1slam::io
