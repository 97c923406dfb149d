// io/session.hpp — a run's whole state in one file, so that it can go on where it stopped: the
// config, the pose graph, the window's prepared scans, the kept keyframes' scans, the motion
// model's memory, the loop closer's, the online trajectory and the statistics. Binary,
// versioned, with a checksum; the layout is in docs/session-format.md. Read back, a session
// continues bit for bit as the run would have.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "a1slam/config.hpp"
#include "a1slam/pipeline.hpp"

namespace a1slam::io {

/// The format version this build writes and the newest it reads.
inline constexpr std::uint32_t kSessionVersion = 8;

struct Session {
  SlamConfig config;
  PipelineState state;
  std::string input;  ///< what the run read (for messages)
};

/// The session of `pipeline` (which read `input`) as bytes.
std::string format_session(const Pipeline& pipeline, const std::string& input);
/// Writes it atomically.
void write_session(const std::filesystem::path& path, const Pipeline& pipeline,
                   const std::string& input);
/// Parses a session; InputError naming `name` and what is wrong (not a session, a newer
/// version, truncated, a checksum that does not match, parts that do not fit together).
Session parse_session(std::string_view bytes, const std::string& name);
Session read_session(const std::filesystem::path& path);
/// A pipeline going on from a session (its parts checked against each other).
std::unique_ptr<Pipeline> restore_pipeline(Session session, const std::string& name);

/// What localizing in a session needs: the config it was mapped with and its kept keyframes
/// where the mapping run left them.
struct SessionMap {
  SlamConfig config;
  std::vector<MapKeyframe> keyframes;
};
/// Reads the session at `path` (its parts checked against each other, as restore_pipeline).
SessionMap read_session_map(const std::filesystem::path& path);

}  // namespace a1slam::io
