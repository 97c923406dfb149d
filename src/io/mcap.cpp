// MCAP (https://mcap.dev/spec): read record by record, chunks decompressed one at a time, the
// summary section used for the topics and counts when it has them, a linear pass when not.
#include <fmt/format.h>
#include <lz4frame.h>
#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <utility>

#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/ros2_storage.hpp"

namespace a1slam::io {

namespace {

constexpr std::string_view kMagic("\x89MCAP0\r\n", 8);
constexpr std::size_t kRecordHeader = 1 + 8;       // opcode, content length
constexpr std::size_t kFooterContent = 8 + 8 + 4;  // summary start, offsets start, crc
constexpr std::size_t kChunkTarget = 1 << 20;      // uncompressed bytes per written chunk
constexpr std::uint64_t kMaxChunk = std::uint64_t{1} << 32;

enum Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kStatistics = 0x0b,
  kDataEnd = 0x0f,
};

std::uint32_t crc_of(std::string_view bytes, std::uint32_t crc = 0) {
  // zlib's crc32 takes at most 4 GiB per call (uInt).
  while (!bytes.empty()) {
    const std::size_t n = std::min<std::size_t>(bytes.size(), 1u << 30);
    crc = static_cast<std::uint32_t>(
        crc32(crc, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(n)));
    bytes.remove_prefix(n);
  }
  return crc;
}

// The fields of one record's content, each read bounds-checked; errors name the record.
class Fields {
 public:
  Fields(std::string_view content, std::string where) : rest_(content), where_(std::move(where)) {}
  std::uint16_t u16() { return number<std::uint16_t>(); }
  std::uint32_t u32() { return number<std::uint32_t>(); }
  std::uint64_t u64() { return number<std::uint64_t>(); }
  std::string_view string() { return take(u32(), "a string"); }
  std::string_view bytes32() { return take(u32(), "a byte array"); }
  std::string_view bytes64() { return take(u64(), "a byte array"); }
  std::string_view rest() { return std::exchange(rest_, {}); }
  bool empty() const { return rest_.empty(); }
  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(fmt::format("{}: {}", where_, what));
  }

 private:
  template <class T>
  T number() {
    T v{};
    std::memcpy(&v, take(sizeof v, "a number").data(), sizeof v);  // MCAP is little-endian
    return v;
  }
  std::string_view take(std::uint64_t size, const char* what) {
    if (size > rest_.size())
      fail(fmt::format("{} of {} bytes runs past the record's end ({} left)", what, size,
                       rest_.size()));
    const std::string_view out = rest_.substr(0, size);
    rest_.remove_prefix(size);
    return out;
  }

  std::string_view rest_;
  std::string where_;
};

// Decompresses a chunk's records, growing the output as the data turns out (never trusting
// the declared size for an allocation) and checking that it comes to exactly that size.
class Decompressor {
 public:
  Decompressor() : zstd_(ZSTD_createDCtx()) {
    LZ4F_createDecompressionContext(&lz4_, LZ4F_VERSION);
  }
  ~Decompressor() {
    ZSTD_freeDCtx(zstd_);
    LZ4F_freeDecompressionContext(lz4_);
  }
  Decompressor(const Decompressor&) = delete;
  Decompressor& operator=(const Decompressor&) = delete;

  void run(std::string_view codec, std::string_view in, std::uint64_t size, std::string* out,
           const Fields& chunk) {
    out->clear();
    if (codec.empty()) {
      if (in.size() != size)
        chunk.fail(fmt::format("an uncompressed chunk of {} bytes declares {}", in.size(), size));
      out->assign(in);
      return;
    }
    if (codec != "zstd" && codec != "lz4")
      chunk.fail(fmt::format("unknown compression '{}' (a1slam reads zstd, lz4 and none)", codec));
    if (size > kMaxChunk) chunk.fail(fmt::format("a chunk of {} bytes is too large", size));
    out->resize(static_cast<std::size_t>(std::min<std::uint64_t>(size, 16 * in.size() + 4096)));
    std::size_t written = 0, read = 0;
    bool frame_done = false;
    while (read < in.size() || !frame_done) {
      if (written == out->size() && out->size() < size)
        out->resize(static_cast<std::size_t>(std::min<std::uint64_t>(size, 2 * out->size() + 1)));
      const std::size_t before_read = read, before_written = written;
      frame_done = codec == "zstd" ? zstd_step(in, &read, out, &written, chunk)
                                   : lz4_step(in, &read, out, &written, chunk);
      if (read == before_read && written == before_written) {
        chunk.fail(written == size ? fmt::format("the chunk decompresses to more than the {} "
                                                 "bytes it declares",
                                                 size)
                                   : std::string("the compressed data ends early (truncated "
                                                 "chunk)"));
      }
    }
    if (written != size)
      chunk.fail(fmt::format("the chunk decompresses to {} bytes, it declares {}", written, size));
    out->resize(written);
  }

 private:
  bool zstd_step(std::string_view in, std::size_t* read, std::string* out, std::size_t* written,
                 const Fields& chunk) {
    ZSTD_inBuffer src{in.data(), in.size(), *read};
    ZSTD_outBuffer dst{out->data(), out->size(), *written};
    const std::size_t r = ZSTD_decompressStream(zstd_, &dst, &src);
    if (ZSTD_isError(r)) {
      ZSTD_DCtx_reset(zstd_, ZSTD_reset_session_only);
      chunk.fail(fmt::format("broken zstd data: {}", ZSTD_getErrorName(r)));
    }
    *read = src.pos;
    *written = dst.pos;
    return r == 0;
  }
  bool lz4_step(std::string_view in, std::size_t* read, std::string* out, std::size_t* written,
                const Fields& chunk) {
    std::size_t src_size = in.size() - *read, dst_size = out->size() - *written;
    const std::size_t r = LZ4F_decompress(lz4_, out->data() + *written, &dst_size,
                                          in.data() + *read, &src_size, nullptr);
    if (LZ4F_isError(r)) {
      LZ4F_resetDecompressionContext(lz4_);
      chunk.fail(fmt::format("broken lz4 data: {}", LZ4F_getErrorName(r)));
    }
    *read += src_size;
    *written += dst_size;
    return r == 0;
  }

  ZSTD_DCtx* zstd_;
  LZ4F_dctx* lz4_ = nullptr;
};

struct PendingMessage {
  std::int64_t log_time;
  std::uint16_t channel;
  std::string_view data;
};

class McapReader final : public Ros2StorageReader {
 public:
  explicit McapReader(const std::filesystem::path& path) : name_(path.string()) {
    file_.open(path, std::ios::binary);
    if (!file_) throw InputError(name_ + ": cannot open");
    file_.seekg(0, std::ios::end);
    size_ = static_cast<std::uint64_t>(file_.tellg());
    if (read_at(0, std::min<std::uint64_t>(size_, kMagic.size())) != kMagic)
      throw InputError(name_ + ": not an MCAP file (no magic bytes)");
    data_end_ = size_;
    read_footer();
    read_header();
    // The summary is enough when it counts the messages and repeats every channel (a writer
    // may leave the channels out of it).
    if (has_statistics_ && channels_.size() >= summary_channels_)
      finish_summary();
    else
      count_messages();
    if (footer_at_ == 0) summary_.description += "; not closed (no footer: cut short?)";
    rewind();
  }

  const Ros2StorageSummary& summary() const override { return summary_; }

  bool next(StoredMessage* message) override {
    while (pending_at_ == pending_.size()) {
      if (!read_next_record(&pending_)) return false;
    }
    const PendingMessage& m = pending_[pending_at_++];
    message->topic = topic_of(m.channel, m.log_time);
    message->log_time = m.log_time;
    message->data = m.data;
    return true;
  }

 private:
  std::string read_at(std::uint64_t offset, std::uint64_t size) {
    std::string out(static_cast<std::size_t>(size), '\0');
    file_.clear();
    file_.seekg(static_cast<std::streamoff>(offset));
    file_.read(out.data(), static_cast<std::streamsize>(size));
    if (static_cast<std::uint64_t>(file_.gcount()) != size)
      throw InputError(fmt::format("{}: cannot read {} bytes at byte {}", name_, size, offset));
    return out;
  }

  std::string where(std::uint64_t offset) const {
    return fmt::format("{}: byte {}", name_, offset);
  }

  void read_footer() {
    const std::uint64_t tail = kRecordHeader + kFooterContent + kMagic.size();
    if (size_ < kMagic.size() + tail) return;
    const std::string bytes = read_at(size_ - tail, tail);
    if (bytes.substr(kRecordHeader + kFooterContent) != kMagic) return;  // cut short: no footer
    footer_at_ = size_ - tail;
    data_end_ = footer_at_;
    Fields f(std::string_view(bytes).substr(kRecordHeader), where(footer_at_));
    if (static_cast<std::uint8_t>(bytes[0]) != kFooter)
      f.fail("the record before the end magic is not a footer");
    const std::uint64_t summary_start = f.u64();
    f.u64();  // summary offset section: not needed, the summary is read whole
    const std::uint32_t summary_crc = f.u32();
    if (summary_start == 0) return;
    if (summary_start < kMagic.size() || summary_start > footer_at_)
      f.fail(fmt::format("the summary start {} is outside the file", summary_start));
    data_end_ = summary_start;
    const std::string summary = read_at(summary_start, footer_at_ - summary_start);
    if (summary_crc != 0) {
      const std::uint32_t crc =
          crc_of(std::string_view(bytes).substr(0, kRecordHeader + 16), crc_of(summary));
      if (crc != summary_crc)
        f.fail(fmt::format("summary CRC {:08x}, expected {:08x}", crc, summary_crc));
    }
    for_each_record(summary, name_ + ": byte ", summary_start, [&](std::uint8_t op, Fields& r) {
      if (op == kSchema || op == kChannel) definition(op, r);
      if (op == kStatistics) statistics(r);
    });
  }

  void read_header() {
    std::uint8_t op = 0;
    std::string content;
    pos_ = kMagic.size();
    if (!read_record(&op, &content) || op != kHeader)
      throw InputError(where(kMagic.size()) + ": an MCAP file starts with a header record");
    Fields f(content, where(kMagic.size()));
    profile_ = f.string();
    library_ = f.string();
  }

  // Records of an in-memory section (summary, chunk) in order; a record is named by `prefix`
  // and its offset plus `base`.
  template <class F>
  static void for_each_record(std::string_view bytes, const std::string& prefix, std::uint64_t base,
                              F&& f) {
    std::size_t at = 0;
    while (at < bytes.size()) {
      const std::string where = prefix + std::to_string(base + at);
      if (bytes.size() - at < kRecordHeader)
        throw InputError(where + ": a record header runs past the section's end");
      std::uint64_t length = 0;
      std::memcpy(&length, bytes.data() + at + 1, 8);
      if (length > bytes.size() - at - kRecordHeader)
        throw InputError(
            fmt::format("{}: a record of {} bytes runs past the section's end", where, length));
      Fields r(bytes.substr(at + kRecordHeader, length), where);
      f(static_cast<std::uint8_t>(bytes[at]), r);
      at += kRecordHeader + length;
    }
  }

  // Reads the data-section record at pos_; false at the data section's end.
  bool read_record(std::uint8_t* op, std::string* content) {
    record_at_ = pos_;
    if (pos_ >= data_end_) return false;
    if (data_end_ - pos_ < kRecordHeader)
      throw InputError(where(pos_) + ": the file ends inside a record header (truncated?)");
    const std::string head = read_at(pos_, kRecordHeader);
    std::uint64_t length = 0;
    std::memcpy(&length, head.data() + 1, 8);
    if (length > data_end_ - pos_ - kRecordHeader)
      throw InputError(
          fmt::format("{}: a record of {} bytes runs past the end of the data ({} "
                      "bytes left; truncated?)",
                      where(pos_), length, data_end_ - pos_ - kRecordHeader));
    *op = static_cast<std::uint8_t>(head[0]);
    *content = read_at(pos_ + kRecordHeader, length);
    if (*op != kDataEnd) data_crc_ = crc_of(*content, crc_of(head, data_crc_));
    pos_ += kRecordHeader + length;
    return true;
  }

  void rewind() {
    pos_ = kMagic.size();
    data_crc_ = crc_of(kMagic);
    pending_.clear();
    pending_at_ = 0;
    done_ = false;
  }

  // Reads records until messages are found (appended to `out`, sorted by log time) or the
  // data section ends.
  bool read_next_record(std::vector<PendingMessage>* out) {
    out->clear();
    pending_at_ = 0;
    std::uint8_t op = 0;
    while (!done_ && read_record(&op, &record_)) {
      Fields f(record_, where(record_at_));
      if (op == kMessage) {
        out->push_back(message(f));
        return true;
      }
      if (op == kChunk) {
        chunk(f, out);
        if (!out->empty()) return true;
      } else if (op == kSchema || op == kChannel) {
        definition(op, f);
      } else if (op == kDataEnd) {
        const std::uint32_t crc = f.u32();
        if (crc != 0 && crc != data_crc_)
          f.fail(fmt::format("data section CRC {:08x}, expected {:08x}", data_crc_, crc));
        done_ = true;
      } else if (op == kFooter) {
        done_ = true;
      }
    }
    done_ = true;
    return false;
  }

  PendingMessage message(Fields& f) {
    PendingMessage m;
    m.channel = f.u16();
    f.u32();  // sequence
    m.log_time = static_cast<std::int64_t>(f.u64());
    f.u64();  // publish time
    m.data = f.rest();
    return m;
  }

  void chunk(Fields& f, std::vector<PendingMessage>* out) {
    f.u64();  // message start and end times: the messages' own are used
    f.u64();
    const std::uint64_t size = f.u64();
    const std::uint32_t crc = f.u32();
    const std::string_view codec = f.string();
    const std::string_view compressed = f.bytes64();
    decompressor_.run(codec, compressed, size, &chunk_, f);
    if (crc != 0 && crc_of(chunk_) != crc)
      f.fail(fmt::format("chunk CRC {:08x}, expected {:08x}", crc_of(chunk_), crc));
    const std::string prefix =
        fmt::format("{}: chunk at byte {}, uncompressed byte ", name_, record_at_);
    for_each_record(chunk_, prefix, 0, [&](std::uint8_t op, Fields& r) {
      if (op == kMessage) out->push_back(message(r));
      if (op == kSchema || op == kChannel) definition(op, r);
    });
    std::stable_sort(out->begin(), out->end(),
                     [](const auto& a, const auto& b) { return a.log_time < b.log_time; });
  }

  void definition(std::uint8_t op, Fields& f) {
    if (op == kSchema) {
      const std::uint16_t id = f.u16();
      schemas_[id] = std::string(f.string());
      return;
    }
    const std::uint16_t id = f.u16();
    const std::uint16_t schema = f.u16();
    const std::string topic(f.string());
    const std::string encoding(f.string());
    if (channels_.count(id) != 0) return;  // repeated in the summary
    const auto type = schemas_.find(schema);
    if (schema != 0 && type == schemas_.end())
      f.fail(fmt::format("channel {} ({}) uses schema {}, which no earlier record defines", id,
                         topic, schema));
    channels_[id] = summary_.topics.size();
    summary_.topics.push_back({topic, schema == 0 ? "" : type->second, encoding, 0});
  }

  void statistics(Fields& f) {
    has_statistics_ = true;
    summary_.messages = f.u64();
    f.u16();  // schemas
    summary_channels_ = f.u32();
    f.u32();  // attachments
    f.u32();  // metadata
    f.u32();  // chunks
    summary_.start_ns = static_cast<std::int64_t>(f.u64());
    summary_.end_ns = static_cast<std::int64_t>(f.u64());
    counts_.clear();
    Fields counts(f.bytes32(), name_ + ": statistics record");
    while (!counts.empty()) {
      const std::uint16_t channel = counts.u16();
      counts_[channel] = counts.u64();
    }
  }

  std::size_t topic_of(std::uint16_t channel, std::int64_t log_time) const {
    const auto it = channels_.find(channel);
    if (it == channels_.end())
      throw InputError(
          fmt::format("{}: a message at time {} ns on channel {}, which no channel "
                      "record defines",
                      where(record_at_), log_time, channel));
    return it->second;
  }

  // Without a statistics record: one pass over the data for the counts and time range.
  void count_messages() {
    rewind();
    summary_.messages = 0;
    std::vector<PendingMessage> batch;
    std::map<std::uint16_t, std::uint64_t> counts;
    bool first = true;
    while (read_next_record(&batch)) {
      for (const auto& m : batch) {
        topic_of(m.channel, m.log_time);
        ++counts[m.channel];
        ++summary_.messages;
        summary_.start_ns = first ? m.log_time : std::min(summary_.start_ns, m.log_time);
        summary_.end_ns = first ? m.log_time : std::max(summary_.end_ns, m.log_time);
        first = false;
      }
    }
    counts_ = std::move(counts);
    finish_summary();
  }

  void finish_summary() {
    for (const auto& [channel, count] : counts_) {
      if (const auto it = channels_.find(channel); it != channels_.end())
        summary_.topics[it->second].message_count = count;
    }
    summary_.description = fmt::format("mcap, profile '{}', written by '{}'", profile_, library_);
  }

  std::string name_;
  std::ifstream file_;
  std::uint64_t size_ = 0, data_end_ = 0, footer_at_ = 0, pos_ = 0, record_at_ = 0;
  std::uint32_t data_crc_ = 0, summary_channels_ = 0;
  std::string profile_, library_, record_, chunk_;
  std::map<std::uint16_t, std::string> schemas_;
  std::map<std::uint16_t, std::size_t> channels_;
  std::map<std::uint16_t, std::uint64_t> counts_;
  bool has_statistics_ = false, done_ = false;
  Ros2StorageSummary summary_;
  std::vector<PendingMessage> pending_;
  std::size_t pending_at_ = 0;
  Decompressor decompressor_;
};

// Builds record contents field by field (little-endian, as MCAP is).
class RecordBuilder {
 public:
  RecordBuilder& u16(std::uint16_t v) { return put(v); }
  RecordBuilder& u32(std::uint32_t v) { return put(v); }
  RecordBuilder& u64(std::uint64_t v) { return put(v); }
  RecordBuilder& string(std::string_view s) {
    u32(static_cast<std::uint32_t>(s.size()));
    out_.append(s);
    return *this;
  }
  RecordBuilder& bytes(std::string_view s) {
    out_.append(s);
    return *this;
  }
  const std::string& content() const { return out_; }
  std::string record(std::uint8_t op) const {
    std::string r(1, static_cast<char>(op));
    const std::uint64_t length = out_.size();
    r.append(reinterpret_cast<const char*>(&length), 8);
    return r + out_;
  }

 private:
  template <class T>
  RecordBuilder& put(T v) {
    out_.append(reinterpret_cast<const char*>(&v), sizeof v);
    return *this;
  }
  std::string out_;
};

class McapWriter final : public Ros2StorageWriter {
 public:
  McapWriter(const std::filesystem::path& path, McapCompression compression)
      : name_(path.string()), compression_(compression) {
    file_.open(path, std::ios::binary | std::ios::trunc);
    if (!file_) throw std::runtime_error(name_ + ": cannot write");
    put(kMagic);
    put(RecordBuilder().string("ros2").string("a1slam").record(kHeader));
  }

  std::size_t add_topic(const std::string& name, const std::string& type,
                        const std::string& definition) override {
    const auto id = static_cast<std::uint16_t>(channels_.size() + 1);
    definitions_.push_back(
        RecordBuilder().u16(id).string(type).string("ros2msg").string(definition).record(kSchema));
    // No channel metadata: rosbag2 stores the QoS profiles here, a1slam has none to give.
    definitions_.push_back(
        RecordBuilder().u16(id).u16(id).string(name).string("cdr").u32(0).record(kChannel));
    put(definitions_[definitions_.size() - 2]);
    put(definitions_.back());
    channels_.push_back(0);
    return channels_.size() - 1;
  }

  void write(std::size_t topic, std::int64_t log_time, std::string_view cdr) override {
    const auto time = static_cast<std::uint64_t>(log_time);
    if (messages_ == 0 || time < start_) start_ = time;
    end_ = std::max(end_, time);
    if (chunk_.empty()) chunk_start_ = chunk_end_ = time;
    chunk_start_ = std::min(chunk_start_, time);
    chunk_end_ = std::max(chunk_end_, time);
    chunk_ += RecordBuilder()
                  .u16(static_cast<std::uint16_t>(topic + 1))
                  .u32(static_cast<std::uint32_t>(channels_[topic]))
                  .u64(time)
                  .u64(time)
                  .bytes(cdr)
                  .record(kMessage);
    ++channels_[topic];
    ++messages_;
    if (chunk_.size() >= kChunkTarget) flush_chunk();
  }

  void finish() override {
    flush_chunk();
    put(RecordBuilder().u32(crc_).record(kDataEnd));
    const std::uint64_t summary_start = written_;
    crc_ = 0;
    for (const std::string& d : definitions_) put(d);
    RecordBuilder counts;
    for (std::size_t i = 0; i < channels_.size(); ++i)
      counts.u16(static_cast<std::uint16_t>(i + 1)).u64(channels_[i]);
    put(RecordBuilder()
            .u64(messages_)
            .u16(static_cast<std::uint16_t>(channels_.size()))
            .u32(static_cast<std::uint32_t>(channels_.size()))
            .u32(0)
            .u32(0)
            .u32(chunks_)
            .u64(start_)
            .u64(end_)
            .string(counts.content())
            .record(kStatistics));
    const std::string footer = RecordBuilder().u64(summary_start).u64(0).u32(0).record(kFooter);
    put(std::string_view(footer).substr(0, footer.size() - 4));  // the CRC covers up to here
    const std::uint32_t summary_crc = crc_;
    put(std::string_view(reinterpret_cast<const char*>(&summary_crc), 4));
    put(kMagic);
    file_.close();
    if (!file_) throw std::runtime_error(name_ + ": write failed");
  }

 private:
  void put(std::string_view bytes) {
    file_.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    crc_ = crc_of(bytes, crc_);
    written_ += bytes.size();
  }

  void flush_chunk() {
    if (chunk_.empty()) return;
    std::string packed;
    const char* codec = "";
    if (compression_ == McapCompression::zstd) {
      codec = "zstd";
      packed.resize(ZSTD_compressBound(chunk_.size()));
      const std::size_t n =
          ZSTD_compress(packed.data(), packed.size(), chunk_.data(), chunk_.size(), 3);
      if (ZSTD_isError(n)) throw std::runtime_error(name_ + ": zstd: " + ZSTD_getErrorName(n));
      packed.resize(n);
    } else if (compression_ == McapCompression::lz4) {
      codec = "lz4";
      LZ4F_preferences_t preferences{};
      preferences.frameInfo.contentSize = chunk_.size();
      packed.resize(LZ4F_compressFrameBound(chunk_.size(), &preferences));
      const std::size_t n = LZ4F_compressFrame(packed.data(), packed.size(), chunk_.data(),
                                               chunk_.size(), &preferences);
      if (LZ4F_isError(n)) throw std::runtime_error(name_ + ": lz4: " + LZ4F_getErrorName(n));
      packed.resize(n);
    } else {
      packed = chunk_;
    }
    put(RecordBuilder()
            .u64(chunk_start_)
            .u64(chunk_end_)
            .u64(chunk_.size())
            .u32(crc_of(chunk_))
            .string(codec)
            .u64(packed.size())
            .bytes(packed)
            .record(kChunk));
    chunk_.clear();
    ++chunks_;
  }

  std::string name_;
  McapCompression compression_;
  std::ofstream file_;
  std::uint32_t crc_ = 0, chunks_ = 0;
  std::uint64_t written_ = 0, messages_ = 0, start_ = 0, end_ = 0, chunk_start_ = 0, chunk_end_ = 0;
  std::vector<std::string> definitions_;  // schema and channel records, again in the summary
  std::vector<std::uint64_t> channels_;   // messages per channel
  std::string chunk_;
};

}  // namespace

std::unique_ptr<Ros2StorageReader> open_mcap(const std::filesystem::path& path) {
  return std::make_unique<McapReader>(path);
}

std::unique_ptr<Ros2StorageWriter> create_mcap(const std::filesystem::path& path,
                                               McapCompression compression) {
  return std::make_unique<McapWriter>(path, compression);
}

}  // namespace a1slam::io
