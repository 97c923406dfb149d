#include "a1slam/io/session.hpp"

#include <zlib.h>

#include <bit>
#include <cstring>
#include <limits>
#include <map>

#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/config_yaml.hpp"

namespace a1slam::io {

namespace {

static_assert(std::endian::native == std::endian::little,
              "session files are little-endian; this build writes them as the machine does");

constexpr char kMagic[8] = {'A', '1', 'S', 'L', 'A', 'M', 'S', 'N'};
constexpr std::size_t kHeaderSize = 8 + 4 + 8 + 4;  // magic, version, payload size, CRC-32

// Section tags: four ASCII letters, read as a little-endian u32.
constexpr std::uint32_t tag(const char (&name)[5]) {
  return static_cast<std::uint32_t>(name[0]) | static_cast<std::uint32_t>(name[1]) << 8 |
         static_cast<std::uint32_t>(name[2]) << 16 | static_cast<std::uint32_t>(name[3]) << 24;
}

std::uint32_t crc32_of(std::string_view bytes) {
  uLong crc = crc32(0L, Z_NULL, 0);
  for (std::size_t at = 0; at < bytes.size();) {  // zlib takes uInt lengths
    const auto n = static_cast<uInt>(std::min<std::size_t>(bytes.size() - at, 1u << 30));
    crc = crc32(crc, reinterpret_cast<const Bytef*>(bytes.data() + at), n);
    at += n;
  }
  return static_cast<std::uint32_t>(crc);
}

class Writer {
 public:
  template <class T>
  void raw(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  void u8(std::uint8_t v) { raw(v); }
  void u32(std::uint32_t v) { raw(v); }
  void u64(std::size_t v) { raw(static_cast<std::uint64_t>(v)); }
  void f64(double v) { raw(v); }
  void flag(bool v) { u8(v ? 1 : 0); }
  void text(const std::string& s) {
    u64(s.size());
    bytes_ += s;
  }
  void pose(const SE2& p) {
    for (const double v : {p.x(), p.y(), p.theta(), p.cos_theta(), p.sin_theta()}) f64(v);
  }
  template <class Enum>
  void counts(const std::map<Enum, std::size_t>& m) {
    u64(m.size());
    for (const auto& [key, n] : m) {
      u8(static_cast<std::uint8_t>(key));
      u64(n);
    }
  }
  /// Appends `body` as section `id`.
  void section(std::uint32_t id, const Writer& body) {
    u32(id);
    u64(body.bytes_.size());
    bytes_ += body.bytes_;
  }
  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
};

class Reader {
 public:
  Reader(std::string_view bytes, std::string name, std::size_t offset)
      : bytes_(bytes), name_(std::move(name)), offset_(offset) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(name_ + ": " + what + " (byte " + std::to_string(offset_ + at_) + ")");
  }
  template <class T>
  T raw() {
    static_assert(std::is_trivially_copyable_v<T>);
    if (bytes_.size() - at_ < sizeof(T)) fail("truncated");
    T value;
    std::memcpy(&value, bytes_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return value;
  }
  std::uint8_t u8() { return raw<std::uint8_t>(); }
  std::uint32_t u32() { return raw<std::uint32_t>(); }
  std::uint64_t u64() { return raw<std::uint64_t>(); }
  double f64() { return raw<double>(); }
  bool flag() {
    const std::uint8_t v = u8();
    if (v > 1) fail("a flag that is neither 0 nor 1");
    return v == 1;
  }
  double finite() {
    const double v = f64();
    if (!std::isfinite(v)) fail("a value that is not finite");
    return v;
  }
  /// A count of items of at least `item_bytes` each, checked against what is left.
  std::size_t count(std::size_t item_bytes) {
    const std::uint64_t n = u64();
    if (n > (bytes_.size() - at_) / std::max<std::size_t>(item_bytes, 1))
      fail("a count of " + std::to_string(n) + " beyond the end");
    return static_cast<std::size_t>(n);
  }
  std::string text() {
    const std::size_t n = count(1);
    std::string s(bytes_.substr(at_, n));
    at_ += n;
    return s;
  }
  SE2 pose() {
    double v[5];
    for (double& x : v) x = f64();
    try {
      return SE2::exactly(v[0], v[1], v[2], v[3], v[4]);
    } catch (const std::invalid_argument&) {
      fail("a pose that is not one");
    }
  }
  template <class Enum>
  Enum enumeration(Enum last) {
    const std::uint8_t v = u8();
    if (v > static_cast<std::uint8_t>(last)) fail("an unknown value " + std::to_string(v));
    return static_cast<Enum>(v);
  }
  template <class Enum>
  std::map<Enum, std::size_t> counts(Enum last) {
    std::map<Enum, std::size_t> m;
    for (std::size_t n = count(9); n > 0; --n) {
      const Enum key = enumeration(last);
      m[key] = u64();
    }
    return m;
  }
  /// The next section's body, which must be `id`.
  Reader section(std::uint32_t id, const char* name) {
    if (u32() != id) fail(std::string("expected the ") + name + " section");
    const std::size_t n = count(1);
    Reader body(bytes_.substr(at_, n), name_, offset_ + at_);
    at_ += n;
    return body;
  }
  void expect_end() const {
    if (at_ != bytes_.size()) fail("bytes left over");
  }

 private:
  std::string_view bytes_;
  std::string name_;
  std::size_t offset_ = 0, at_ = 0;
};

// The last enumerator of each enum stored (a new one goes after these).
constexpr FactorKind kLastFactorKind = FactorKind::loop;
constexpr RobustKernel kLastKernel = RobustKernel::dcs;
constexpr RegistrationStatus kLastStatus = RegistrationStatus::implausible;
constexpr ScanRejection kLastRejection = ScanRejection::too_few_points;
constexpr Anchor kLastAnchor = Anchor::yaw_search;
constexpr CorrelativeOutcome kLastCorrelative = CorrelativeOutcome::refused;
constexpr LoopRejection kLastLoopRejection = LoopRejection::implausible;

void write_graph(const PoseGraph& g, Writer* w) {
  w->u64(g.size());
  for (std::size_t i = 0; i < g.size(); ++i) {
    w->f64(g.time(i));
    w->pose(g.pose(i));
    w->flag(g.keyframe(i));
  }
  w->u64(g.factors().size());
  for (const Factor& f : g.factors()) {
    w->u8(static_cast<std::uint8_t>(f.kind));
    w->u64(f.from);
    w->u64(f.to);
    w->pose(f.measurement);
    for (int k = 0; k < 9; ++k) w->f64(f.information(k / 3, k % 3));
    w->u8(static_cast<std::uint8_t>(f.kernel));
    w->f64(f.kernel_width);
  }
}

PoseGraph read_graph(Reader r) {
  PoseGraph g;
  for (std::size_t n = r.count(49); n > 0; --n) {
    const double time = r.finite();
    const SE2 pose = r.pose();
    g.add_pose(time, pose, r.flag());
  }
  for (std::size_t n = r.count(138); n > 0; --n) {
    Factor f;
    f.kind = r.enumeration(kLastFactorKind);
    f.from = r.u64();
    f.to = r.u64();
    f.measurement = r.pose();
    for (int k = 0; k < 9; ++k) f.information(k / 3, k % 3) = r.finite();
    f.kernel = r.enumeration(kLastKernel);
    f.kernel_width = r.finite();
    if (!(f.kernel_width > 0.0)) r.fail("a kernel width that is not positive");
    try {
      g.add_factor(f);
    } catch (const std::invalid_argument& e) {
      r.fail(e.what());
    }
  }
  r.expect_end();
  return g;
}

void write_prepared(const PreparedScan& s, Writer* w) {
  w->f64(s.timestamp);
  w->u64(s.points.size());
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    w->f64(s.points[i].x());
    w->f64(s.points[i].y());
    for (int k = 0; k < 4; ++k) w->f64(s.covariances[i](k / 2, k % 2));
    w->f64(s.times[i]);
  }
  w->u64(s.isolated.size());
  for (std::size_t i = 0; i < s.isolated.size(); ++i) {
    w->f64(s.isolated[i].x());
    w->f64(s.isolated[i].y());
    w->f64(s.isolated_times[i]);
  }
  w->u64(s.beams);
  w->u64(s.valid_beams);
}

std::shared_ptr<const PreparedScan> read_prepared(Reader& r) {
  auto s = std::make_shared<PreparedScan>();
  s->timestamp = r.finite();
  for (std::size_t n = r.count(56); n > 0; --n) {
    const double x = r.finite(), y = r.finite();
    s->points.emplace_back(x, y);
    Eigen::Matrix2d c;
    for (int k = 0; k < 4; ++k) c(k / 2, k % 2) = r.finite();
    s->covariances.push_back(c);
    s->times.push_back(r.finite());
  }
  for (std::size_t n = r.count(24); n > 0; --n) {
    const double x = r.finite(), y = r.finite();
    s->isolated.emplace_back(x, y);
    s->isolated_times.push_back(r.finite());
  }
  s->beams = r.u64();
  s->valid_beams = r.u64();
  index_points(s.get());
  return s;
}

void write_map_scan(const MapScan& s, Writer* w) {
  for (const auto* points : {&s.points, &s.no_return}) {
    w->u64(points->size());
    for (const Eigen::Vector2f& p : *points) {
      w->raw(p.x());
      w->raw(p.y());
    }
  }
}

// A place descriptor: u32 rings, u32 sectors, its cells a bit each (ring after ring), padded to
// whole bytes.
void write_place(const PlaceDescriptor& d, Writer* w) {
  w->u32(static_cast<std::uint32_t>(d.rings()));
  w->u32(static_cast<std::uint32_t>(d.sectors()));
  const std::vector<std::uint8_t>& cells = d.cells();
  for (std::size_t at = 0; at < cells.size(); at += 8) {
    std::uint8_t byte = 0;
    for (std::size_t bit = 0; bit < 8 && at + bit < cells.size(); ++bit)
      byte |= static_cast<std::uint8_t>(cells[at + bit] << bit);
    w->u8(byte);
  }
}

PlaceDescriptor read_place(Reader& r) {
  const std::uint32_t rings = r.u32(), sectors = r.u32();
  if (rings > 1000 || sectors > 1000)
    r.fail("a place descriptor of more than 1000 rings or sectors");
  std::vector<std::uint8_t> cells(static_cast<std::size_t>(rings) * sectors);
  for (std::size_t at = 0; at < cells.size(); at += 8) {
    const std::uint8_t byte = r.u8();
    for (std::size_t bit = 0; bit < 8 && at + bit < cells.size(); ++bit)
      cells[at + bit] = (byte >> bit) & 1;
  }
  try {
    return PlaceDescriptor::from_cells(static_cast<int>(rings), static_cast<int>(sectors),
                                       std::move(cells));
  } catch (const std::invalid_argument& e) {
    r.fail(e.what());
  }
}

std::shared_ptr<const MapScan> read_map_scan(Reader& r) {
  auto s = std::make_shared<MapScan>();
  for (auto* points : {&s->points, &s->no_return}) {
    for (std::size_t n = r.count(8); n > 0; --n) {
      const auto x = r.raw<float>(), y = r.raw<float>();
      if (!std::isfinite(x) || !std::isfinite(y)) r.fail("a point that is not finite");
      points->emplace_back(x, y);
    }
  }
  return s;
}

void write_counts(const RegistrationCounts& c, Writer* w) {
  for (const std::size_t n : {c.total, c.factors, c.degenerate, c.poor_fit, c.iterations})
    w->u64(n);
  w->f64(c.fitness_sum);
  w->counts(c.failed);
}

RegistrationCounts read_counts(Reader& r) {
  RegistrationCounts c;
  for (std::size_t* n : {&c.total, &c.factors, &c.degenerate, &c.poor_fit, &c.iterations})
    *n = r.u64();
  c.fitness_sum = r.f64();
  c.failed = r.counts(kLastStatus);
  return c;
}

void write_record(const ScanRecord& s, Writer* w) {
  w->f64(s.time);
  w->f64(s.timings.preprocess);
  w->f64(s.timings.registration);
  w->f64(s.timings.solve);
  w->f64(s.timings.total);
  for (const std::uint32_t n : {s.registrations, s.factors, s.iterations, s.loop_closures})
    w->u64(n);
  w->f64(s.fitness);
  w->u8(static_cast<std::uint8_t>(s.anchor));
  w->flag(s.keyframe);
  w->flag(s.motion_only);
  w->flag(s.turn_hypothesis);
}

constexpr std::size_t kRecordBytes = 5 * 8 + 4 * 8 + 8 + 4;

ScanRecord read_record(Reader& r) {
  ScanRecord s;
  s.time = r.f64();
  s.timings.preprocess = r.f64();
  s.timings.registration = r.f64();
  s.timings.solve = r.f64();
  s.timings.total = r.f64();
  const auto u32 = [&r] {
    const std::uint64_t n = r.u64();
    if (n > std::numeric_limits<std::uint32_t>::max()) r.fail("a per-scan count too large");
    return static_cast<std::uint32_t>(n);
  };
  s.registrations = u32();
  s.factors = u32();
  s.iterations = u32();
  s.loop_closures = u32();
  s.fitness = r.f64();
  s.anchor = r.enumeration(kLastAnchor);
  s.keyframe = r.flag();
  s.motion_only = r.flag();
  s.turn_hypothesis = r.flag();
  return s;
}

void write_solve(const SolveReport& s, Writer* w) {
  w->raw(static_cast<std::int32_t>(s.iterations));
  w->flag(s.converged);
  w->f64(s.initial_cost);
  w->f64(s.final_cost);
  w->u64(s.variables);
  w->u64(s.factors);
}

SolveReport read_solve(Reader& r) {
  SolveReport s;
  s.iterations = r.raw<std::int32_t>();
  s.converged = r.flag();
  s.initial_cost = r.f64();
  s.final_cost = r.f64();
  s.variables = r.u64();
  s.factors = r.u64();
  return s;
}

void write_stats(const PipelineStats& s, Writer* w) {
  for (const std::size_t n : {s.scans, s.accepted, s.keyframes}) w->u64(n);
  write_counts(s.registrations, w);
  w->counts(s.rejected);
  w->counts(s.anchors);
  w->counts(s.correlative);
  for (const std::size_t n :
       {s.redeskews, s.motion_only, s.standing_still, s.odometry_jumps, s.imu_ignored,
        s.turn_hypotheses, s.held, s.window_iterations, s.inferred_sweeps})
    w->u64(n);
  w->f64(s.inferred_sweep_time);
  w->u64(s.kept_keyframes);
  w->u64(s.global_solves);
  w->f64(s.global_seconds);
  w->u64(s.global_lag_scans);
  write_solve(s.last_global.solve, w);
  w->raw(static_cast<std::int32_t>(s.last_global.stages));
  w->u64(s.last_global.loops);
  w->u64(s.last_global.outliers);
  w->u64(s.records.size());
  for (const ScanRecord& record : s.records) write_record(record, w);
}

PipelineStats read_stats(Reader r) {
  PipelineStats s;
  for (std::size_t* n : {&s.scans, &s.accepted, &s.keyframes}) *n = r.u64();
  s.registrations = read_counts(r);
  s.rejected = r.counts(kLastRejection);
  s.anchors = r.counts(kLastAnchor);
  s.correlative = r.counts(kLastCorrelative);
  for (std::size_t* n :
       {&s.redeskews, &s.motion_only, &s.standing_still, &s.odometry_jumps, &s.imu_ignored,
        &s.turn_hypotheses, &s.held, &s.window_iterations, &s.inferred_sweeps})
    *n = r.u64();
  s.inferred_sweep_time = r.f64();
  s.kept_keyframes = r.u64();
  s.global_solves = r.u64();
  s.global_seconds = r.f64();
  s.global_lag_scans = r.u64();
  s.last_global.solve = read_solve(r);
  s.last_global.stages = r.raw<std::int32_t>();
  s.last_global.loops = r.u64();
  s.last_global.outliers = r.u64();
  for (std::size_t n = r.count(kRecordBytes); n > 0; --n) s.records.push_back(read_record(r));
  r.expect_end();
  return s;
}

std::string format_payload(const Pipeline& pipeline, const std::string& input) {
  const PipelineState s = pipeline.state();
  Writer out, w;
  w.text(input);
  w.text(dump_config(pipeline.config()));
  out.section(tag("CONF"), w);
  w = {};
  write_graph(s.graph, &w);
  out.section(tag("GRPH"), w);
  w = {};
  w.u64(s.window.size());
  for (const Keyframe& k : s.window) {
    w.u64(k.pose);
    write_prepared(*k.scan, &w);
  }
  out.section(tag("WNDW"), w);
  w = {};
  w.u64(s.motion.imu.size());
  for (const auto& [time, rate] : s.motion.imu) {
    w.f64(time);
    w.f64(rate);
  }
  w.flag(s.motion.last_odometry.has_value());
  if (s.motion.last_odometry) w.pose(*s.motion.last_odometry);
  w.flag(s.motion.last_registered);
  w.flag(s.motion.velocity_measured);
  w.u64(s.motion.session_start);
  w.flag(s.motion.session_pose.has_value());
  if (s.motion.session_pose) w.pose(*s.motion.session_pose);
  out.section(tag("MOTN"), w);
  w = {};
  w.u64(s.loops.kept.size());
  for (const StoredKeyframe& k : s.loops.kept) {
    w.u64(k.pose);
    w.f64(k.travel);
    write_map_scan(*k.scan, &w);
    write_place(k.place, &w);
  }
  w.f64(s.loops.travel_at_search);
  for (const std::size_t n :
       {s.loops.stats.searches, s.loops.stats.candidates, s.loops.stats.accepted,
        s.loops.stats.place_searches, s.loops.stats.place_accepted})
    w.u64(n);
  w.counts(s.loops.stats.rejected);
  out.section(tag("LOOP"), w);
  w = {};
  w.u64(s.online.size());
  for (const StampedPose& p : s.online.poses()) {
    w.f64(p.time);
    w.pose(p.pose);
  }
  out.section(tag("ONLN"), w);
  w = {};
  write_stats(s.stats, &w);
  out.section(tag("STAT"), w);
  w = {};
  w.u64(s.judged_factors);
  w.u64(s.loop_factors.size());
  for (const std::size_t id : s.loop_factors) w.u64(id);
  w.flag(s.global_solve_due);
  out.section(tag("PIPE"), w);
  return out.bytes();
}

}  // namespace

std::string format_session(const Pipeline& pipeline, const std::string& input) {
  const std::string payload = format_payload(pipeline, input);
  Writer header;
  for (const char c : kMagic) header.raw(c);
  header.u32(kSessionVersion);
  header.u64(payload.size());
  header.u32(crc32_of(payload));
  return header.bytes() + payload;
}

void write_session(const std::filesystem::path& path, const Pipeline& pipeline,
                   const std::string& input) {
  write_file_atomic(path, format_session(pipeline, input));
}

Session parse_session(std::string_view bytes, const std::string& name) {
  Reader header(bytes.substr(0, std::min(bytes.size(), kHeaderSize)), name, 0);
  char magic[8];
  for (char& c : magic) c = header.raw<char>();
  if (std::memcmp(magic, kMagic, sizeof(kMagic)) != 0) header.fail("not an a1slam session file");
  const std::uint32_t version = header.u32();
  if (version != kSessionVersion) {
    header.fail("session format version " + std::to_string(version) + ", written by " +
                (version > kSessionVersion ? "a newer" : "an older") +
                " a1slam; this one reads version " + std::to_string(kSessionVersion));
  }
  const std::uint64_t size = header.u64();
  const std::uint32_t crc = header.u32();
  if (size != bytes.size() - kHeaderSize) {
    header.fail("truncated or padded: the header gives " + std::to_string(size) +
                " bytes of contents, the file has " + std::to_string(bytes.size() - kHeaderSize));
  }
  const std::string_view payload = bytes.substr(kHeaderSize);
  if (crc32_of(payload) != crc) header.fail("corrupt: its checksum does not match its contents");

  Reader r(payload, name, kHeaderSize);
  Session session;
  Reader conf = r.section(tag("CONF"), "CONF");
  session.input = conf.text();
  try {
    apply_config_yaml(conf.text(), name + " (its config)", &session.config);
    session.config.validate();
  } catch (const std::invalid_argument& e) {
    conf.fail(std::string("its config: ") + e.what());
  }
  conf.expect_end();
  PipelineState& s = session.state;
  s.graph = read_graph(r.section(tag("GRPH"), "GRPH"));
  Reader window = r.section(tag("WNDW"), "WNDW");
  for (std::size_t n = window.count(8); n > 0; --n) {
    const std::size_t pose = window.u64();
    s.window.push_back({pose, read_prepared(window)});
  }
  window.expect_end();
  Reader motion = r.section(tag("MOTN"), "MOTN");
  for (std::size_t n = motion.count(16); n > 0; --n) {
    const double time = motion.finite();
    s.motion.imu.emplace_back(time, motion.finite());
  }
  if (motion.flag()) s.motion.last_odometry = motion.pose();
  s.motion.last_registered = motion.flag();
  s.motion.velocity_measured = motion.flag();
  s.motion.session_start = motion.u64();
  if (motion.flag()) s.motion.session_pose = motion.pose();
  motion.expect_end();
  Reader loops = r.section(tag("LOOP"), "LOOP");
  for (std::size_t n = loops.count(32); n > 0; --n) {
    StoredKeyframe k;
    k.pose = loops.u64();
    k.travel = loops.finite();
    k.scan = read_map_scan(loops);
    k.place = read_place(loops);
    s.loops.kept.push_back(std::move(k));
  }
  s.loops.travel_at_search = loops.f64();
  for (std::size_t* n :
       {&s.loops.stats.searches, &s.loops.stats.candidates, &s.loops.stats.accepted,
        &s.loops.stats.place_searches, &s.loops.stats.place_accepted})
    *n = loops.u64();
  s.loops.stats.rejected = loops.counts(kLastLoopRejection);
  loops.expect_end();
  Reader online = r.section(tag("ONLN"), "ONLN");
  for (std::size_t n = online.count(48); n > 0; --n) {
    const double time = online.finite();
    const SE2 pose = online.pose();
    if (!s.online.empty() && !(time > s.online.end_time())) online.fail("times not increasing");
    s.online.push_back(time, pose);
  }
  online.expect_end();
  s.stats = read_stats(r.section(tag("STAT"), "STAT"));
  Reader pipe = r.section(tag("PIPE"), "PIPE");
  s.judged_factors = pipe.u64();
  for (std::size_t n = pipe.count(8); n > 0; --n) s.loop_factors.push_back(pipe.u64());
  s.global_solve_due = pipe.flag();
  pipe.expect_end();
  r.expect_end();
  return session;
}

Session read_session(const std::filesystem::path& path) {
  return parse_session(read_file(path), path.string());
}

std::unique_ptr<Pipeline> restore_pipeline(Session session, const std::string& name) {
  try {
    return std::make_unique<Pipeline>(std::move(session.config), std::move(session.state));
  } catch (const std::invalid_argument& e) {
    throw InputError(name + ": " + e.what());
  }
}

SessionMap read_session_map(const std::filesystem::path& path) {
  Session session = read_session(path);
  SessionMap map;
  map.config = session.config;
  map.keyframes = restore_pipeline(std::move(session), path.string())->map_keyframes();
  return map;
}

}  // namespace a1slam::io
