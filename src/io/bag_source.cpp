#include <fmt/format.h>

#include <vector>

#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/bag.hpp"
#include "bag_topics.hpp"

namespace a1slam::io {

std::string BagSource::describe() const {
  const BagTopics t = topics();
  return fmt::format("bag: scans on {}, gyro on {}, odometry on {}", t.scan,
                     t.imu.empty() ? "-" : t.imu, t.odometry.empty() ? "-" : t.odometry);
}

std::string choose_topic(const std::map<std::string, std::string>& types_by_topic,
                         const std::string& wanted, const std::string& type, bool required,
                         const std::string& bag) {
  if (!wanted.empty()) {
    const auto it = types_by_topic.find(wanted);
    if (it == types_by_topic.end())
      throw InputError(bag + ": no topic '" + wanted + "' in the bag");
    if (it->second != type)
      throw InputError(bag + ": topic '" + wanted + "' has type " + it->second + ", expected " +
                       type);
    return wanted;
  }
  std::vector<std::string> found;
  for (const auto& [topic, t] : types_by_topic) {
    if (t == type) found.push_back(topic);
  }
  if (found.empty()) {
    if (required) throw InputError(bag + ": no " + type + " topic in the bag");
    return {};
  }
  if (found.size() > 1) {
    std::string list;
    for (const auto& f : found) list += (list.empty() ? "" : ", ") + f;
    throw InputError(bag + ": several " + type + " topics (" + list + "): choose one");
  }
  return found.front();
}

}  // namespace a1slam::io
