// rosbag2's SQLite3 storage: tables `topics` (id, name, type, serialization_format, ...) and
// `messages` (id, topic_id, timestamp, data), read with SQLite's own library.
#include <fmt/format.h>
#include <sqlite3.h>

#include <map>
#include <memory>

#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/ros2_storage.hpp"

namespace a1slam::io {

namespace {

// A URI for sqlite3_open_v2: `immutable=1` opens a WAL-mode database in a read-only folder
// (plain read-only mode would try to create the -shm file there) and writes nothing beside it.
std::string immutable_uri(const std::filesystem::path& path) {
  std::string uri = "file:";
  for (const char c : std::filesystem::absolute(path).string()) {
    if (c == '%' || c == '?' || c == '#' || static_cast<unsigned char>(c) < 0x20)
      uri += fmt::format("%{:02X}", static_cast<unsigned char>(c));
    else
      uri += c;
  }
  return uri + "?immutable=1";
}

class Database {
 public:
  Database(const std::filesystem::path& path, bool write) : name_(path.string()) {
    const int flags =
        write ? SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE : SQLITE_OPEN_READONLY | SQLITE_OPEN_URI;
    const std::string target = write ? path.string() : immutable_uri(path);
    if (sqlite3_open_v2(target.c_str(), &db_, flags, nullptr) != SQLITE_OK) {
      const std::string why = db_ != nullptr ? sqlite3_errmsg(db_) : "out of memory";
      sqlite3_close(db_);
      throw InputError(name_ + ": cannot open as SQLite: " + why);
    }
  }
  ~Database() { sqlite3_close(db_); }
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(fmt::format("{}: {}: {}", name_, what, sqlite3_errmsg(db_)));
  }
  void execute(const char* sql) {
    if (sqlite3_exec(db_, sql, nullptr, nullptr, nullptr) != SQLITE_OK) fail(sql);
  }
  sqlite3* handle() const { return db_; }
  const std::string& name() const { return name_; }

 private:
  std::string name_;
  sqlite3* db_ = nullptr;
};

class Statement {
 public:
  Statement(const Database& db, const char* sql) : db_(db) {
    if (sqlite3_prepare_v2(db.handle(), sql, -1, &stmt_, nullptr) != SQLITE_OK)
      db.fail(fmt::format("not a rosbag2 database ({})", sql));
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  /// True while there is a row; a failure (a corrupt page) is an InputError.
  bool step() {
    const int r = sqlite3_step(stmt_);
    if (r == SQLITE_ROW) return true;
    if (r == SQLITE_DONE) return false;
    db_.fail("reading failed");
  }
  void reset() { sqlite3_reset(stmt_); }
  std::int64_t integer(int column) const { return sqlite3_column_int64(stmt_, column); }
  std::string text(int column) const {
    const auto* p = sqlite3_column_text(stmt_, column);
    return p == nullptr ? "" : reinterpret_cast<const char*>(p);
  }
  std::string_view blob(int column) const {
    const void* p = sqlite3_column_blob(stmt_, column);
    const int n = sqlite3_column_bytes(stmt_, column);
    return p == nullptr
               ? std::string_view()
               : std::string_view(static_cast<const char*>(p), static_cast<std::size_t>(n));
  }
  void bind(int index, std::int64_t v) { check(sqlite3_bind_int64(stmt_, index, v)); }
  void bind(int index, const std::string& v) {
    check(sqlite3_bind_text(stmt_, index, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT));
  }
  void bind_blob(int index, std::string_view v) {
    check(sqlite3_bind_blob(stmt_, index, v.data(), static_cast<int>(v.size()), SQLITE_STATIC));
  }

 private:
  void check(int r) const {
    if (r != SQLITE_OK) db_.fail("binding a value failed");
  }
  const Database& db_;
  sqlite3_stmt* stmt_ = nullptr;
};

class SqliteReader final : public Ros2StorageReader {
 public:
  explicit SqliteReader(const std::filesystem::path& path)
      : db_(path, false),
        messages_(db_, "SELECT topic_id, timestamp, data FROM messages ORDER BY timestamp, id") {
    Statement topics(db_, "SELECT id, name, type, serialization_format FROM topics ORDER BY id");
    while (topics.step()) {
      topic_of_id_[topics.integer(0)] = summary_.topics.size();
      summary_.topics.push_back({topics.text(1), topics.text(2), topics.text(3), 0});
    }
    Statement counts(db_,
                     "SELECT topic_id, COUNT(*), MIN(timestamp), MAX(timestamp) FROM messages "
                     "GROUP BY topic_id");
    bool first = true;
    while (counts.step()) {
      const auto n = static_cast<std::uint64_t>(counts.integer(1));
      if (const auto it = topic_of_id_.find(counts.integer(0)); it != topic_of_id_.end())
        summary_.topics[it->second].message_count = n;
      summary_.messages += n;
      summary_.start_ns =
          first ? counts.integer(2) : std::min(summary_.start_ns, counts.integer(2));
      summary_.end_ns = first ? counts.integer(3) : std::max(summary_.end_ns, counts.integer(3));
      first = false;
    }
    summary_.description = "sqlite3";
  }

  const Ros2StorageSummary& summary() const override { return summary_; }

  bool next(StoredMessage* message) override {
    if (!messages_.step()) return false;
    ++row_;
    const auto it = topic_of_id_.find(messages_.integer(0));
    if (it == topic_of_id_.end())
      throw InputError(
          fmt::format("{}: message {} is on topic id {}, which the topics table "
                      "does not have",
                      db_.name(), row_, messages_.integer(0)));
    message->topic = it->second;
    message->log_time = messages_.integer(1);
    message->data = messages_.blob(2);
    return true;
  }

 private:
  Database db_;
  Statement messages_;
  Ros2StorageSummary summary_;
  std::map<std::int64_t, std::size_t> topic_of_id_;
  std::size_t row_ = 0;
};

// The layout rosbag2 writes today (schema version 4): the definitions of the message types
// beside the topics, so a reader needs no ROS installation to know them.
constexpr const char* kCreateTables = R"(
CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
INSERT INTO schema VALUES (4, '');
CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL,
                      metadata TEXT NOT NULL);
CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
                    serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL,
                    type_description_hash TEXT NOT NULL);
CREATE TABLE message_definitions(id INTEGER PRIMARY KEY, topic_type TEXT NOT NULL,
                                 encoding TEXT NOT NULL, encoded_message_definition TEXT NOT NULL,
                                 type_description_hash TEXT NOT NULL);
CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL,
                      timestamp INTEGER NOT NULL, data BLOB NOT NULL);
CREATE INDEX timestamp_idx ON messages (timestamp ASC);
BEGIN;
)";

class SqliteWriter final : public Ros2StorageWriter {
 public:
  explicit SqliteWriter(const std::filesystem::path& path) : db_(path, true) {
    db_.execute(kCreateTables);
    insert_ = std::make_unique<Statement>(
        db_, "INSERT INTO messages (topic_id, timestamp, data) VALUES (?, ?, ?)");
  }

  std::size_t add_topic(const std::string& name, const std::string& type,
                        const std::string& definition) override {
    const auto id = static_cast<std::int64_t>(++topics_);
    Statement topic(db_, "INSERT INTO topics VALUES (?, ?, ?, 'cdr', '', '')");
    topic.bind(1, id);
    topic.bind(2, name);
    topic.bind(3, type);
    topic.step();
    Statement def(db_, "INSERT INTO message_definitions VALUES (?, ?, 'ros2msg', ?, '')");
    def.bind(1, id);
    def.bind(2, type);
    def.bind(3, definition);
    def.step();
    return topics_ - 1;
  }

  void write(std::size_t topic, std::int64_t log_time, std::string_view cdr) override {
    insert_->reset();
    insert_->bind(1, static_cast<std::int64_t>(topic + 1));
    insert_->bind(2, log_time);
    insert_->bind_blob(3, cdr);
    insert_->step();
  }

  void finish() override { db_.execute("COMMIT;"); }

 private:
  Database db_;
  std::unique_ptr<Statement> insert_;
  std::size_t topics_ = 0;
};

}  // namespace

std::unique_ptr<Ros2StorageReader> open_sqlite_bag(const std::filesystem::path& path) {
  return std::make_unique<SqliteReader>(path);
}

std::unique_ptr<Ros2StorageWriter> create_sqlite_bag(const std::filesystem::path& path) {
  return std::make_unique<SqliteWriter>(path);
}

std::unique_ptr<Ros2StorageReader> open_ros2_storage(const std::filesystem::path& path) {
  if (path.extension() == ".mcap") return open_mcap(path);
  if (path.extension() == ".db3") return open_sqlite_bag(path);
  throw InputError(path.string() + ": not a rosbag2 storage file (.mcap or .db3)");
}

}  // namespace a1slam::io
