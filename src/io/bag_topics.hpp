// bag_topics.hpp — choosing a bag's topics by type, the same for ROS1 and ROS 2 bags.
// Internal to the io library.
#pragma once

#include <map>
#include <string>

namespace a1slam::io {

/// The topic of `type`: `wanted` (checked to exist and be of that type), else the only topic of
/// that type; "" when there is none and it is not `required`. InputError naming `bag`
/// otherwise (none, several and none chosen, the wrong type).
std::string choose_topic(const std::map<std::string, std::string>& types_by_topic,
                         const std::string& wanted, const std::string& type, bool required,
                         const std::string& bag);

}  // namespace a1slam::io
