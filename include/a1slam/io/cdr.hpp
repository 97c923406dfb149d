// io/cdr.hpp — OMG CDR, the encoding of ROS 2 messages in rosbag2 files: a 4-byte
// encapsulation header (big- or little-endian plain CDR), then the fields, each aligned to its
// own size counted from the end of that header (XCDR1, as ROS 2's rmw layers write it).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace a1slam::io {

/// Reads fields in order. Every read is bounds-checked: a message too short for its fields is
/// an InputError naming `where` and the byte offset. Trailing bytes are allowed (writers pad
/// messages to a multiple of 4).
class CdrReader {
 public:
  CdrReader(std::string_view bytes, std::string where);
  std::uint8_t u8();
  std::uint32_t u32();
  std::int32_t i32() { return static_cast<std::int32_t>(u32()); }
  float f32();
  double f64();
  std::string string();
  /// A sequence's element count, checked against the bytes left (each element takes at least
  /// `min_element_bytes`), so a corrupt count cannot ask for gigabytes.
  std::uint32_t sequence_size(std::size_t min_element_bytes);
  /// Fixed-size array of doubles (covariances): skipped or read into `out`.
  void f64_array(std::size_t count, double* out = nullptr);

 private:
  const char* take(std::size_t size, std::size_t alignment);
  void align(std::size_t size);

  std::string_view body_;
  std::string where_;
  std::size_t at_ = 0;
  bool big_endian_ = false;
};

/// Writes little-endian CDR (the encapsulation header included), as rmw implementations do on
/// every platform a1slam runs on.
class CdrWriter {
 public:
  CdrWriter();
  void u32(std::uint32_t v) { put(&v, sizeof v); }
  void i32(std::int32_t v) { put(&v, sizeof v); }
  void f32(float v) { put(&v, sizeof v); }
  void f64(double v) { put(&v, sizeof v); }
  void string(std::string_view s);
  const std::string& bytes() const { return out_; }

 private:
  void put(const void* value, std::size_t size);

  std::string out_;
};

}  // namespace a1slam::io
