#include "a1slam/io/bag_structure.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <map>
#include <set>
#include <vector>

#include "a1slam/io/atomic_file.hpp"

namespace a1slam::io {

namespace {

constexpr std::string_view kMagic = "#ROSBAG V2.0\n";
enum Op : std::uint8_t {
  message_data = 2,
  bag_header = 3,
  index_data = 4,
  chunk = 5,
  chunk_info = 6,
  connection = 7
};

// One record: a header of name=value fields and a block of data, both within the bytes.
struct Record {
  std::size_t start = 0, data_begin = 0, data_end = 0;
  std::uint8_t op = 0;
  std::map<std::string, std::string_view, std::less<>> fields;
};

class BagWalk {
 public:
  BagWalk(std::string_view bytes, const std::string& name) : bytes_(bytes), name_(name) {}

  void check() {
    if (bytes_.substr(0, kMagic.size()) != kMagic)
      throw InputError(name_ + ": not a ROS1 bag (no '#ROSBAG V2.0' at the start)");
    const Record header = read_record(kMagic.size(), bytes_.size());
    if (header.op != bag_header) fail(header.start, "the first record is not the bag header");
    const std::uint64_t index_pos = number<std::uint64_t>(header, "index_pos");
    const std::uint32_t connections = number<std::uint32_t>(header, "conn_count");
    const std::uint32_t chunks = number<std::uint32_t>(header, "chunk_count");
    if (index_pos == 0)
      throw InputError(name_ +
                       ": the bag has no index (its recording was cut short); "
                       "'rosbag reindex' it first");
    std::set<std::size_t> starts, chunk_starts;
    std::size_t chunk_size = 0, indexed_connections = 0, chunk_infos = 0;
    std::set<std::size_t> chunk_records;  // starts of the current chunk's inner records
    bool chunk_walked = false;
    for (std::size_t at = header.data_end; at < bytes_.size();) {
      const Record r = read_record(at, bytes_.size());
      starts.insert(r.start);
      if (r.op == chunk) {
        chunk_starts.insert(r.start);
        chunk_size = number<std::uint32_t>(r, "size");
        chunk_walked = text(r, "compression") == "none";
        chunk_records.clear();
        if (chunk_walked) walk_chunk(r, chunk_size, &chunk_records);
      } else if (r.op == index_data) {
        check_index(r, chunk_size, chunk_walked ? &chunk_records : nullptr);
      } else if (r.op == connection) {
        if (r.start >= index_pos) ++indexed_connections;
        read_fields(r.data_begin, r.data_end);  // the connection's own header
      } else if (r.op == chunk_info) {
        ++chunk_infos;
        const std::uint64_t chunk_pos = number<std::uint64_t>(r, "chunk_pos");
        if (chunk_starts.count(chunk_pos) == 0)
          fail(r.start, fmt::format("chunk_pos {} is not the start of a chunk", chunk_pos));
        const std::uint32_t count = number<std::uint32_t>(r, "count");
        if (r.data_end - r.data_begin != 8ull * count)
          fail(r.start, "chunk info data does not hold its connection counts");
      } else if (r.op != message_data) {
        fail(r.start, fmt::format("unknown record op {}", r.op));
      }
      at = r.data_end;
    }
    if (starts.count(index_pos) == 0)
      fail(header.start, fmt::format("index_pos {} is not the start of a record", index_pos));
    if (indexed_connections != connections || chunk_infos != chunks)
      fail(index_pos, fmt::format("the index holds {} connections and {} chunks, the header says "
                                  "{} and {}",
                                  indexed_connections, chunk_infos, connections, chunks));
  }

 private:
  [[noreturn]] void fail(std::size_t offset, const std::string& what) const {
    throw InputError(fmt::format("{}: corrupt bag at byte {}: {}", name_, offset, what));
  }

  std::uint32_t u32(std::size_t at, std::size_t limit) const {
    if (at > limit || limit - at < 4) fail(at, "a length runs past the end");
    std::uint32_t v = 0;
    std::memcpy(&v, bytes_.data() + at, 4);  // bags are little endian, as this machine
    return v;
  }

  std::map<std::string, std::string_view, std::less<>> read_fields(std::size_t begin,
                                                                   std::size_t end) const {
    std::map<std::string, std::string_view, std::less<>> fields;
    for (std::size_t at = begin; at < end;) {
      const std::uint32_t length = u32(at, end);
      if (length > end - at - 4) fail(at, fmt::format("a header field of {} bytes", length));
      const std::string_view field = bytes_.substr(at + 4, length);
      const std::size_t equals = field.find('=');
      if (equals == std::string_view::npos) fail(at, "a header field without '='");
      fields.emplace(std::string(field.substr(0, equals)), field.substr(equals + 1));
      at += 4 + length;
    }
    return fields;
  }

  Record read_record(std::size_t at, std::size_t limit) const {
    Record r;
    r.start = at;
    const std::uint32_t header_length = u32(at, limit);
    if (header_length > limit - at - 4)
      fail(at, fmt::format("a record header of {} bytes", header_length));
    const std::size_t header_end = at + 4 + header_length;
    r.fields = read_fields(at + 4, header_end);
    const std::uint32_t data_length = u32(header_end, limit);
    if (data_length > limit - header_end - 4)
      fail(at, fmt::format("record data of {} bytes", data_length));
    r.data_begin = header_end + 4;
    r.data_end = r.data_begin + data_length;
    const auto op = r.fields.find("op");
    if (op == r.fields.end() || op->second.size() != 1) fail(at, "a record without its op");
    r.op = static_cast<std::uint8_t>(op->second[0]);
    return r;
  }

  template <class T>
  T number(const Record& r, std::string_view field) const {
    const auto it = r.fields.find(field);
    if (it == r.fields.end() || it->second.size() != sizeof(T))
      fail(r.start, fmt::format("field '{}' missing or not {} bytes", field, sizeof(T)));
    T v = 0;
    std::memcpy(&v, it->second.data(), sizeof(T));
    return v;
  }

  std::string_view text(const Record& r, std::string_view field) const {
    const auto it = r.fields.find(field);
    if (it == r.fields.end()) fail(r.start, fmt::format("field '{}' missing", field));
    return it->second;
  }

  void walk_chunk(const Record& c, std::size_t size, std::set<std::size_t>* inner) const {
    if (c.data_end - c.data_begin != size)
      fail(c.start, "an uncompressed chunk whose size is not its length");
    for (std::size_t at = c.data_begin; at < c.data_end;) {
      const Record r = read_record(at, c.data_end);
      if (r.op != message_data && r.op != connection)
        fail(r.start, fmt::format("record op {} inside a chunk", r.op));
      if (r.op == connection) read_fields(r.data_begin, r.data_end);
      inner->insert(r.start - c.data_begin);
      at = r.data_end;
    }
  }

  void check_index(const Record& r, std::size_t chunk_size,
                   const std::set<std::size_t>* inner) const {
    if (number<std::uint32_t>(r, "ver") != 1) fail(r.start, "index data of an unknown version");
    const std::uint32_t count = number<std::uint32_t>(r, "count");
    if (r.data_end - r.data_begin != 12ull * count)
      fail(r.start, "index data does not hold its entries");
    for (std::size_t i = 0; i < count; ++i) {
      const std::uint32_t offset = u32(r.data_begin + 12 * i + 8, r.data_end);
      if (offset >= chunk_size || (inner != nullptr && inner->count(offset) == 0))
        fail(r.start, fmt::format("index entry {} points to offset {} of a {}-byte chunk", i,
                                  offset, chunk_size));
    }
  }

  std::string_view bytes_;
  const std::string& name_;
};

}  // namespace

void check_bag_structure(std::string_view bytes, const std::string& name) {
  BagWalk(bytes, name).check();
}

void check_bag_structure(const std::filesystem::path& path) {
  const std::string name = path.string();
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) throw InputError(name + ": cannot open: " + std::strerror(errno));
  struct stat info {};
  if (::fstat(fd, &info) != 0 || info.st_size == 0) {
    ::close(fd);
    throw InputError(name + ": empty or unreadable bag");
  }
  const auto size = static_cast<std::size_t>(info.st_size);
  void* map = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE, fd, 0);
  ::close(fd);
  if (map == MAP_FAILED) throw InputError(name + ": cannot map: " + std::strerror(errno));
  try {
    check_bag_structure(std::string_view(static_cast<const char*>(map), size), name);
  } catch (...) {
    ::munmap(map, size);
    throw;
  }
  ::munmap(map, size);
}

}  // namespace a1slam::io
