#include "a1slam/io/cdr.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cstring>

#include "a1slam/io/atomic_file.hpp"

namespace a1slam::io {

namespace {
constexpr std::size_t kEncapsulation = 4;
}

CdrReader::CdrReader(std::string_view bytes, std::string where) : where_(std::move(where)) {
  if (bytes.size() < kEncapsulation)
    throw InputError(
        fmt::format("{}: a CDR message of {} bytes has no header", where_, bytes.size()));
  // Representation identifier: 0x0000 CDR big-endian, 0x0001 CDR little-endian. The
  // parameter-list kinds (0x0002, 0x0003) are not used for ROS 2 messages.
  if (bytes[0] != 0 || (bytes[1] != 0 && bytes[1] != 1))
    throw InputError(fmt::format("{}: not plain CDR (encapsulation {:02x} {:02x})", where_,
                                 static_cast<unsigned char>(bytes[0]),
                                 static_cast<unsigned char>(bytes[1])));
  big_endian_ = bytes[1] == 0;
  body_ = bytes.substr(kEncapsulation);
}

void CdrReader::align(std::size_t size) { at_ = (at_ + size - 1) / size * size; }

const char* CdrReader::take(std::size_t size, std::size_t alignment) {
  align(alignment);
  if (at_ > body_.size() || body_.size() - at_ < size)
    throw InputError(fmt::format("{}: the message ends at byte {}, a field needs {} more", where_,
                                 body_.size() + kEncapsulation,
                                 at_ + size - std::min(at_, body_.size())));
  const char* p = body_.data() + at_;
  at_ += size;
  return p;
}

namespace {
template <class T>
T load(const char* p, bool big_endian) {
  T v;
  std::memcpy(&v, p, sizeof v);
  if (big_endian != (std::endian::native == std::endian::big)) {
    auto* b = reinterpret_cast<unsigned char*>(&v);
    std::reverse(b, b + sizeof v);
  }
  return v;
}
}  // namespace

std::uint8_t CdrReader::u8() { return static_cast<std::uint8_t>(*take(1, 1)); }
std::uint32_t CdrReader::u32() { return load<std::uint32_t>(take(4, 4), big_endian_); }
float CdrReader::f32() { return load<float>(take(4, 4), big_endian_); }
double CdrReader::f64() { return load<double>(take(8, 8), big_endian_); }

std::string CdrReader::string() {
  // Length includes the terminating NUL; some writers give 0 for an empty string.
  const std::uint32_t length = sequence_size(1);
  if (length == 0) return {};
  const char* p = take(length, 1);
  return std::string(p, p[length - 1] == '\0' ? length - 1 : length);
}

std::uint32_t CdrReader::sequence_size(std::size_t min_element_bytes) {
  const std::uint32_t count = u32();
  const std::size_t left = body_.size() - at_;
  if (min_element_bytes > 0 && count > left / min_element_bytes)
    throw InputError(
        fmt::format("{}: a sequence of {} elements at byte {} does not fit in the {} "
                    "bytes left",
                    where_, count, at_ + kEncapsulation - 4, left));
  return count;
}

void CdrReader::f64_array(std::size_t count, double* out) {
  for (std::size_t i = 0; i < count; ++i) {
    const double v = f64();
    if (out != nullptr) out[i] = v;
  }
}

CdrWriter::CdrWriter() : out_("\x00\x01\x00\x00", kEncapsulation) {}

void CdrWriter::put(const void* value, std::size_t size) {
  const std::size_t body = out_.size() - kEncapsulation;
  out_.append((size - body % size) % size, '\0');
  out_.append(static_cast<const char*>(value), size);
}

void CdrWriter::string(std::string_view s) {
  u32(static_cast<std::uint32_t>(s.size() + 1));
  out_.append(s);
  out_.push_back('\0');
}

}  // namespace a1slam::io
