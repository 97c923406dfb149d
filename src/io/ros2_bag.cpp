#include "a1slam/io/ros2_bag.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <map>

#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/ros2_messages.hpp"
#include "bag_topics.hpp"

namespace a1slam::io {

namespace {

constexpr const char* kMetadata = "metadata.yaml";

bool is_storage_file(const std::filesystem::path& path) {
  return path.extension() == ".mcap" || path.extension() == ".db3";
}

std::string storage_of(const std::filesystem::path& file) {
  return file.extension() == ".mcap" ? "mcap" : "sqlite3";
}

struct Metadata {
  int version = 0;
  std::string storage;
  std::vector<std::filesystem::path> files;
  std::uint64_t messages = 0;
  std::map<std::string, std::pair<std::string, std::uint64_t>> topics;  // format, count
};

Metadata read_metadata(const std::filesystem::path& dir) {
  const std::filesystem::path path = dir / kMetadata;
  const std::string name = path.string();
  Metadata m;
  try {
    const YAML::Node root = YAML::Load(read_file(path));
    const YAML::Node info = root["rosbag2_bagfile_information"];
    if (!info || !info.IsMap())
      throw InputError(name +
                       ": no 'rosbag2_bagfile_information' map (not a rosbag2 metadata file)");
    m.version = info["version"].as<int>(0);
    m.storage = info["storage_identifier"].as<std::string>("");
    m.messages = info["message_count"].as<std::uint64_t>(0);
    const std::string compression = info["compression_format"].as<std::string>("");
    if (!compression.empty())
      throw InputError(fmt::format(
          "{}: the bag's files are compressed ({}, mode {}): decompress them first (ros2 bag "
          "decompress)",
          name, compression, info["compression_mode"].as<std::string>("?")));
    for (const auto& file : info["relative_file_paths"]) {
      // Bags of older rosbag2 versions list the files with the bag folder's name in front.
      std::filesystem::path relative = file.as<std::string>();
      if (!std::filesystem::exists(dir / relative) &&
          std::filesystem::exists(dir / relative.filename()))
        relative = relative.filename();
      m.files.push_back(dir / relative);
    }
    for (const auto& entry : info["topics_with_message_count"]) {
      const YAML::Node topic = entry["topic_metadata"];
      m.topics[topic["name"].as<std::string>()] = {
          topic["serialization_format"].as<std::string>(""),
          entry["message_count"].as<std::uint64_t>(0)};
    }
  } catch (const YAML::Exception& e) {
    throw InputError(fmt::format("{}:{}: {}", name, e.mark.line + 1, e.msg));
  }
  if (m.files.empty()) throw InputError(name + ": lists no storage files (relative_file_paths)");
  for (const auto& file : m.files) {
    if (!std::filesystem::exists(file))
      throw InputError(fmt::format("{}: lists {}, which is not there", name, file.string()));
    if (!is_storage_file(file))
      throw InputError(fmt::format("{}: {} is not an .mcap or .db3 file", name, file.string()));
  }
  return m;
}

// Warnings where metadata.yaml disagrees with what the files hold: the files are what is read.
void compare(const Metadata& m, const Ros2BagContents& contents, std::vector<std::string>* out) {
  const std::string name = (contents.files.front().parent_path() / kMetadata).string();
  if (m.messages != contents.messages)
    out->push_back(fmt::format("{}: message_count {}, the files hold {}", name, m.messages,
                               contents.messages));
  for (const Ros2Topic& t : contents.topics) {
    const auto it = m.topics.find(t.name);
    if (it == m.topics.end()) continue;
    if (it->second.first != t.serialization_format)
      out->push_back(fmt::format("{}: topic {} has serialization_format '{}', the files say '{}'",
                                 name, t.name, it->second.first, t.serialization_format));
    if (it->second.second != t.message_count)
      out->push_back(fmt::format("{}: topic {} has {} messages, the files hold {}", name, t.name,
                                 it->second.second, t.message_count));
  }
}

}  // namespace

bool is_ros2_bag(const std::filesystem::path& path) {
  return is_storage_file(path) || std::filesystem::is_directory(path);
}

Ros2BagContents inspect_ros2_bag(const std::filesystem::path& path) {
  Ros2BagContents contents;
  std::optional<Metadata> metadata;
  if (std::filesystem::is_directory(path)) {
    if (!std::filesystem::exists(path / kMetadata))
      throw InputError(path.string() +
                       ": no metadata.yaml (a rosbag2 folder has one; or give its .mcap or .db3 "
                       "file itself)");
    metadata = read_metadata(path);
    contents.metadata_version = metadata->version;
    contents.files = metadata->files;
  } else {
    if (!std::filesystem::exists(path)) throw InputError(path.string() + ": no such file");
    contents.files = {path};
  }
  contents.storage = storage_of(contents.files.front());
  std::map<std::string, std::size_t> index;
  bool first = true;
  for (const auto& file : contents.files) {
    const auto storage = open_ros2_storage(file);
    const Ros2StorageSummary& s = storage->summary();
    contents.file_descriptions.push_back(s.description);
    for (const Ros2Topic& t : s.topics) {
      const auto [it, fresh] = index.emplace(t.name, contents.topics.size());
      if (fresh)
        contents.topics.push_back(t);
      else
        contents.topics[it->second].message_count += t.message_count;
    }
    if (s.messages > 0) {
      contents.start_ns = first ? s.start_ns : std::min(contents.start_ns, s.start_ns);
      contents.end_ns = first ? s.end_ns : std::max(contents.end_ns, s.end_ns);
      first = false;
    }
    contents.messages += s.messages;
  }
  if (metadata) compare(*metadata, contents, &contents.warnings);
  return contents;
}

Ros2BagReader::Ros2BagReader(const std::filesystem::path& path, const BagTopics& topics)
    : name_(path.string()), contents_(inspect_ros2_bag(path)) {
  std::map<std::string, std::string> types;
  for (const Ros2Topic& t : contents_.topics) types[t.name] = canonical_ros2_type(t.type);
  topics_.scan = choose_topic(types, topics.scan, ros2_types::kLaserScan, true, name_);
  topics_.imu = choose_topic(types, topics.imu, ros2_types::kImu, false, name_);
  topics_.odometry = choose_topic(types, topics.odometry, ros2_types::kOdometry, false, name_);
  for (const Ros2Topic& t : contents_.topics) {
    const bool used = t.name == topics_.scan || t.name == topics_.imu || t.name == topics_.odometry;
    if (used && t.serialization_format != "cdr")
      throw InputError(fmt::format("{}: topic {} is serialized as '{}'; a1slam reads cdr", name_,
                                   t.name, t.serialization_format));
    if (t.name == topics_.scan) scans_ = t.message_count;
  }
  open_next_file();
}

Ros2BagReader::~Ros2BagReader() = default;

bool Ros2BagReader::open_next_file() {
  if (file_ == contents_.files.size()) return false;
  storage_ = open_ros2_storage(contents_.files[file_++]);
  file_topics_.clear();
  for (const Ros2Topic& t : storage_->summary().topics) file_topics_.push_back(t.name);
  return true;
}

std::optional<BagRecord> Ros2BagReader::next() {
  StoredMessage m;
  while (storage_ != nullptr) {
    if (!storage_->next(&m)) {
      if (!open_next_file()) storage_.reset();
      continue;
    }
    ++index_;
    const std::string& topic = file_topics_[m.topic];
    const std::string where = fmt::format("{}: message {} on {}", name_, index_, topic);
    if (topic == topics_.scan) {
      Ros2Scan scan = decode_laser_scan(m.data, where);
      if (scan_frame_.empty()) scan_frame_ = scan.frame;
      if (!mount_) {
        for (const LaserMount& t : static_transforms_) {
          if (t.laser == scan_frame_) mount_ = t;
        }
      }
      return BagScan{std::move(scan.scan), odometry_, index_};
    }
    if (topic == topics_.imu) {
      const Ros2Imu imu = decode_imu(m.data, where);
      return BagImu{imu.time, imu.yaw_rate};
    }
    if (topic == topics_.odometry) {
      odometry_ = decode_odometry(m.data, where).pose;
    } else if (topic == "/tf_static") {
      read_static_transforms(m.data, where);
    }
  }
  return std::nullopt;
}

void Ros2BagReader::read_static_transforms(std::string_view cdr, const std::string& where) {
  for (const Ros2Transform& t : decode_tf(cdr, where)) {
    if (static_transforms_.size() >= 256) return;  // a mount is among the first; stay bounded
    static_transforms_.push_back(
        {t.parent, t.child, SE2(t.x, t.y, yaw_from_quaternion(t.rotation))});
  }
}

std::string Ros2BagReader::describe() const {
  std::string out = "ROS 2 " + BagSource::describe();
  if (mount_)
    out += fmt::format(
        "; laser {} mounted in {} at ({:.3f} m, {:.3f} m, {:.1f} deg) per "
        "/tf_static",
        mount_->laser, mount_->parent, mount_->pose.x(), mount_->pose.y(),
        mount_->pose.theta() * 180.0 / M_PI);
  for (const auto& w : contents_.warnings) out += "; warning: " + w;
  return out;
}

Trajectory read_ros2_odometry(const std::filesystem::path& path, const std::string& topic) {
  const Ros2BagContents contents = inspect_ros2_bag(path);
  std::map<std::string, std::string> types;
  for (const Ros2Topic& t : contents.topics) types[t.name] = canonical_ros2_type(t.type);
  const std::string chosen = choose_topic(types, topic, ros2_types::kOdometry, true, path.string());
  Trajectory trajectory;
  std::size_t index = 0;
  for (const auto& file : contents.files) {
    const auto storage = open_ros2_storage(file);
    StoredMessage m;
    while (storage->next(&m)) {
      ++index;
      if (storage->summary().topics[m.topic].name != chosen) continue;
      const Ros2Odometry odom = decode_odometry(
          m.data, fmt::format("{}: message {} on {}", path.string(), index, chosen));
      if (trajectory.empty() || odom.time > trajectory.end_time())
        trajectory.push_back(odom.time, odom.pose);
    }
  }
  if (trajectory.empty()) throw InputError(path.string() + ": no messages on " + chosen);
  return trajectory;
}

Ros2StorageKind ros2_storage_from_string(const std::string& name) {
  if (name == "mcap") return Ros2StorageKind::mcap;
  if (name == "sqlite3") return Ros2StorageKind::sqlite3;
  throw std::invalid_argument("'" + name + "' is not a rosbag2 storage (mcap, sqlite3)");
}

namespace {

struct TimedMessage {
  std::int64_t time;
  std::size_t topic;
  std::string cdr;
};

std::string metadata_yaml(const std::filesystem::path& file, Ros2StorageKind storage,
                          const std::vector<std::pair<std::string, std::string>>& topics,
                          const std::vector<std::uint64_t>& counts, std::int64_t start,
                          std::int64_t end, std::uint64_t messages) {
  std::string out = fmt::format(
      "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: {}\n"
      "  duration:\n    nanoseconds: {}\n  starting_time:\n    nanoseconds_since_epoch: {}\n"
      "  message_count: {}\n  topics_with_message_count:\n",
      storage == Ros2StorageKind::mcap ? "mcap" : "sqlite3", end - start, start, messages);
  for (std::size_t i = 0; i < topics.size(); ++i)
    out += fmt::format(
        "    - topic_metadata:\n        name: {}\n        type: {}\n"
        "        serialization_format: cdr\n        offered_qos_profiles: \"\"\n"
        "      message_count: {}\n",
        topics[i].first, topics[i].second, counts[i]);
  out += fmt::format(
      "  compression_format: \"\"\n  compression_mode: \"\"\n  relative_file_paths:\n    - {}\n"
      "  files:\n    - path: {}\n      starting_time:\n        nanoseconds_since_epoch: {}\n"
      "      duration:\n        nanoseconds: {}\n      message_count: {}\n",
      file.filename().string(), file.filename().string(), start, end - start, messages);
  return out;
}

}  // namespace

void write_simulation_ros2_bag(const std::filesystem::path& dir, const sim::SimulatedRun& run,
                               Ros2StorageKind storage, const BagWriteTopics& topics) {
  const std::vector<std::pair<std::string, std::string>> topic_types = {
      {topics.scan, ros2_types::kLaserScan},
      {topics.imu, ros2_types::kImu},
      {topics.odometry, ros2_types::kOdometry},
      {topics.ground_truth, ros2_types::kPoseStamped}};
  std::vector<TimedMessage> messages;
  for (std::size_t k = 0; k < run.scans.size(); ++k) {
    const Scan& s = run.scans[k];
    // Recorded at the end of the sweep, as a driver publishes the scan.
    messages.push_back({nanoseconds_of(s.timestamp + s.metadata.scan_time), 0,
                        encode_laser_scan(s, topics.frame)});
    messages.push_back(
        {nanoseconds_of(run.odometry[k].time), 2,
         encode_odometry(run.odometry[k].time, run.odometry[k].pose, "odom", "base_link")});
    messages.push_back(
        {nanoseconds_of(run.ground_truth[k].time), 3,
         encode_pose_stamped(run.ground_truth[k].time, run.ground_truth[k].pose, "map")});
  }
  for (const auto& sample : run.imu)
    messages.push_back(
        {nanoseconds_of(sample.time), 1, encode_imu(sample.time, sample.yaw_rate, "imu")});
  std::stable_sort(messages.begin(), messages.end(),
                   [](const auto& a, const auto& b) { return a.time < b.time; });

  const std::filesystem::path temp = dir.string() + ".tmp";
  std::filesystem::remove_all(temp);
  std::filesystem::create_directories(temp);
  const std::string stem =
      dir.filename().empty() ? dir.parent_path().filename().string() : dir.filename().string();
  const std::filesystem::path file =
      temp / (stem + (storage == Ros2StorageKind::mcap ? "_0.mcap" : "_0.db3"));
  {
    auto writer = storage == Ros2StorageKind::mcap ? create_mcap(file, McapCompression::zstd)
                                                   : create_sqlite_bag(file);
    for (const auto& [name, type] : topic_types)
      writer->add_topic(name, type, ros2_message_definition(type));
    for (const TimedMessage& m : messages) writer->write(m.topic, m.time, m.cdr);
    writer->finish();
  }
  std::vector<std::uint64_t> counts(topic_types.size(), 0);
  for (const TimedMessage& m : messages) ++counts[m.topic];
  const std::int64_t start = messages.empty() ? 0 : messages.front().time;
  const std::int64_t end = messages.empty() ? 0 : messages.back().time;
  write_file_atomic(temp / kMetadata,
                    metadata_yaml(file, storage, topic_types, counts, start, end, messages.size()));
  std::filesystem::remove_all(dir);
  std::filesystem::rename(temp, dir);
}

}  // namespace a1slam::io
