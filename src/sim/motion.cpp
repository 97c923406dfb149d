#include "a1slam/sim/motion.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

namespace a1slam::sim {

namespace {

constexpr double kPi = std::numbers::pi;

// A closed or open path as a dense polyline with cumulative arc length.
struct Polyline {
  std::vector<Eigen::Vector2d> points;
  std::vector<double> length;  // cumulative, length[0] = 0
  bool closed = true;

  void finish() {
    if (closed) points.push_back(points.front());
    length.assign(points.size(), 0.0);
    for (std::size_t i = 1; i < points.size(); ++i) {
      length[i] = length[i - 1] + (points[i] - points[i - 1]).norm();
    }
  }
  double total() const { return length.back(); }
  Eigen::Vector2d at(double s) const {
    s = closed ? std::fmod(std::fmod(s, total()) + total(), total()) : std::clamp(s, 0.0, total());
    const auto it = std::upper_bound(length.begin(), length.end(), s);
    const std::size_t i = std::clamp<std::size_t>(it - length.begin(), 1, points.size() - 1);
    const double span = length[i] - length[i - 1];
    const double u = span > 0.0 ? (s - length[i - 1]) / span : 0.0;
    return points[i - 1] + u * (points[i] - points[i - 1]);
  }
  // Heading of the tangent, smoothed over a few centimetres so corners are walked round.
  double heading(double s) const {
    const double h = 0.05;
    Eigen::Vector2d d = at(s + h) - at(s - h);
    if (d.norm() < 1e-9) d = at(s + 2 * h) - at(s);
    return std::atan2(d.y(), d.x());
  }
};

Polyline rounded_rectangle(const Eigen::Vector2d& c, double w, double h) {
  Polyline p;
  const double r = std::min({0.3, 0.25 * w, 0.25 * h});
  const Eigen::Vector2d corners[4] = {{c.x() + w / 2 - r, c.y() - h / 2 + r},
                                      {c.x() + w / 2 - r, c.y() + h / 2 - r},
                                      {c.x() - w / 2 + r, c.y() + h / 2 - r},
                                      {c.x() - w / 2 + r, c.y() - h / 2 + r}};
  for (int k = 0; k < 4; ++k) {
    const double start = -kPi / 2 + k * kPi / 2;
    for (int i = 0; i <= 20; ++i) {
      const double a = start + (kPi / 2) * i / 20.0;
      p.points.push_back(corners[k] + r * Eigen::Vector2d(std::cos(a), std::sin(a)));
    }
  }
  return p;
}

Polyline random_walk(const World& world, const PathSettings& s, std::mt19937_64& rng) {
  // Waypoints in free space, then a Catmull-Rom spline through them.
  std::uniform_real_distribution<double> ux(s.center.x() - s.width / 2, s.center.x() + s.width / 2);
  std::uniform_real_distribution<double> uy(s.center.y() - s.height / 2,
                                            s.center.y() + s.height / 2);
  std::vector<Eigen::Vector2d> waypoints;
  const double needed = s.speed * s.duration + 2.0;
  double length = 0.0;
  int misses = 0;  // rejected candidates since the last accepted waypoint
  for (int attempt = 0; attempt < 200000 && (length < needed || waypoints.size() < 4); ++attempt) {
    if (misses > 2000 && waypoints.size() > 1) {  // cornered: step back and try another way
      length -= (waypoints.back() - waypoints[waypoints.size() - 2]).norm();
      waypoints.pop_back();
      misses = 0;
    }
    ++misses;
    const Eigen::Vector2d p(ux(rng), uy(rng));
    if (world.clearance(p) < s.clearance) continue;
    if (!waypoints.empty()) {
      const double step = (p - waypoints.back()).norm();
      if (step < 0.6 || step > 2.5) continue;
      if (waypoints.size() >= 2) {  // no sharp turns: a walking robot rounds corners
        const Eigen::Vector2d before = waypoints.back() - waypoints[waypoints.size() - 2];
        if (before.dot(p - waypoints.back()) < 0.0) continue;
      }
      // The straight leg must stay clear too.
      bool clear = true;
      for (int i = 1; i < 10 && clear; ++i) {
        clear = world.clearance(waypoints.back() + (p - waypoints.back()) * (i / 10.0)) >=
                0.7 * s.clearance;
      }
      if (!clear) continue;
      length += step;
    }
    waypoints.push_back(p);
    misses = 0;
  }
  if (waypoints.size() < 4) throw std::invalid_argument("random_walk: no free space for the path");
  Polyline p;
  p.closed = false;
  for (std::size_t i = 0; i + 1 < waypoints.size(); ++i) {
    const Eigen::Vector2d& p0 = waypoints[i == 0 ? 0 : i - 1];
    const Eigen::Vector2d& p1 = waypoints[i];
    const Eigen::Vector2d& p2 = waypoints[i + 1];
    const Eigen::Vector2d& p3 = waypoints[std::min(i + 2, waypoints.size() - 1)];
    for (int k = 0; k < 30; ++k) {
      const double t = k / 30.0, t2 = t * t, t3 = t2 * t;
      p.points.push_back(0.5 * (2 * p1 + (p2 - p0) * t + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t2 +
                                (3 * p1 - p0 - 3 * p2 + p3) * t3));
    }
  }
  p.points.push_back(waypoints.back());
  return p;
}

Polyline make_path(const World& world, const PathSettings& s, std::mt19937_64& rng) {
  Polyline p;
  if (s.shape == "circle") {
    for (int i = 0; i < 720; ++i) {
      const double a = -kPi / 2 + 2 * kPi * i / 720.0;
      p.points.push_back(s.center + 0.5 * s.width * Eigen::Vector2d(std::cos(a), std::sin(a)));
    }
  } else if (s.shape == "square") {
    p = rounded_rectangle(s.center, s.width, s.height);
  } else if (s.shape == "figure8") {
    for (int i = 0; i < 1440; ++i) {
      const double a = 2 * kPi * i / 1440.0;
      p.points.push_back(s.center +
                         Eigen::Vector2d(0.5 * s.width * std::sin(a),
                                         0.5 * s.height * std::sin(a) * std::cos(a) * 2.0));
    }
  } else if (s.shape == "random_walk") {
    p = random_walk(world, s, rng);
  } else {
    throw std::invalid_argument("unknown path shape '" + s.shape +
                                "' (circle, square, figure8, random_walk)");
  }
  p.finish();
  return p;
}

// Speed multiplier and yaw offset for teleoperated motion: phases of walking at varied speed
// and standing still, and turn bursts at the full turn rate that start abruptly; a ±90° yaw
// offset makes the robot sidestep along the path.
struct Teleop {
  std::vector<double> speed_factor;
  std::vector<double> yaw_offset;
};

Teleop teleop_profile(const PathSettings& s, std::size_t n, double dt, std::mt19937_64& rng) {
  Teleop t{std::vector<double>(n, 1.0), std::vector<double>(n, 0.0)};
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double factor = 1.0, offset = 0.0, target = 0.0, phase_end = 0.0, turn_next = 1.0;
  const double offsets[] = {0.0, 0.0, kPi / 2, -kPi / 2, kPi / 4, -kPi / 4, 0.8 * kPi, -0.8 * kPi};
  for (std::size_t i = 0; i < n; ++i) {
    const double time = static_cast<double>(i) * dt;
    if (time >= phase_end) {
      const bool stop = u(rng) < 0.3;
      factor = stop ? 0.0 : 0.5 + 1.3 * u(rng);
      phase_end = time + (stop ? 0.5 + u(rng) : 1.0 + 2.0 * u(rng));
    }
    if (time >= turn_next) {
      target = offsets[static_cast<std::size_t>(u(rng) * 8.0) % 8];
      turn_next = time + 1.5 + 2.0 * u(rng);
    }
    const double step = s.max_turn_rate * dt;
    offset += std::clamp(target - offset, -step, step);
    t.speed_factor[i] = factor;
    t.yaw_offset[i] = offset;
  }
  // Smooth speed changes over 0.2 s: legs cannot change speed instantly, turns stay abrupt.
  const std::size_t w = static_cast<std::size_t>(0.1 / dt);
  std::vector<double> smooth(n);
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    sum += t.speed_factor[i];
    if (i >= 2 * w + 1) sum -= t.speed_factor[i - 2 * w - 1];
    smooth[i >= w ? i - w : 0] = sum / static_cast<double>(std::min(i + 1, 2 * w + 1));
  }
  for (std::size_t i = n > w ? n - w : 0; i < n; ++i) smooth[i] = t.speed_factor[i];
  t.speed_factor = smooth;
  return t;
}

}  // namespace

BodyMotion::BodyMotion(const World& world, const PathSettings& path, const GaitSettings& gait,
                       std::uint64_t seed) {
  if (!(path.duration > 0.0) || !(path.speed >= 0.0) || !(path.width > 0.0) ||
      !(path.height > 0.0)) {
    throw std::invalid_argument("motion: duration, width and height must be positive, speed >= 0");
  }
  std::mt19937_64 rng(seed);
  const Polyline line = make_path(world, path, rng);
  duration_ = path.duration;
  const std::size_t n = static_cast<std::size_t>(std::ceil(duration_ / dt_)) + 2;
  const Teleop teleop = path.aggressive
                            ? teleop_profile(path, n, dt_, rng)
                            : Teleop{std::vector<double>(n, 1.0), std::vector<double>(n, 0.0)};
  std::uniform_real_distribution<double> phase(0.0, 2 * kPi);
  std::normal_distribution<double> kick(0.0, gait.jerk);
  const double roll_phase = phase(rng), pitch_phase = phase(rng);
  table_.resize(n);
  double s = 0.0, lateral_kick = 0.0, kick_target = 0.0, next_stance = 0.0, gait_phase = 0.0;
  double heading = line.heading(0.0), heading_rate = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * dt_;
    const double ramp = path.accel_time > 0.0 ? std::min(1.0, t / path.accel_time) : 1.0;
    const double speed = path.speed * ramp * teleop.speed_factor[i];
    if (i > 0) s += speed * dt_;
    const Eigen::Vector2d p = line.at(s);
    // The body turns towards the path's direction at a bounded rate, which itself changes
    // smoothly; the rate wanted is the one that still stops in time (v² = 2 a θ).
    const double turn = normalize_angle(line.heading(s) - heading);
    const double stopping = std::sqrt(2.0 * path.heading_accel * std::abs(turn));
    const double wanted =
        std::copysign(std::min({path.heading_rate, stopping, std::abs(turn) / dt_}), turn);
    heading_rate +=
        std::clamp(wanted - heading_rate, -path.heading_accel * dt_, path.heading_accel * dt_);
    heading += heading_rate * dt_;
    const SE2 nominal(p.x(), p.y(), heading + teleop.yaw_offset[i]);
    Sample& out = table_[i];
    out.nominal = nominal;
    out.body = nominal;
    out.roll = out.pitch = 0.0;
    if (!gait.enabled) continue;
    // The gait runs while walking and fades out when standing (legs stop stepping).
    const double activity = path.speed > 0.0 ? std::min(1.0, speed / (0.5 * path.speed)) : 0.0;
    gait_phase += 2 * kPi * gait.frequency * dt_ * std::max(activity, 0.05);
    if (t >= next_stance) {  // stance change: a small lateral kick, eased in over ~50 ms
      kick_target = activity > 0.1 ? kick(rng) : 0.0;
      next_stance = t + 0.5 / gait.frequency;
    }
    lateral_kick += (kick_target - lateral_kick) * std::min(1.0, dt_ / 0.05);
    const double forward = activity * gait.surge * std::sin(2.0 * gait_phase);
    const double side = activity * gait.sway * std::sin(gait_phase) + lateral_kick;
    const double yaw = activity * gait.yaw_wobble * std::sin(gait_phase + 0.5);
    out.body = nominal * SE2(forward, side, yaw);
    out.roll = (0.3 + 0.7 * activity) * gait.roll * std::sin(gait_phase + roll_phase);
    out.pitch = (0.3 + 0.7 * activity) * gait.pitch * std::sin(2.0 * gait_phase + pitch_phase);
  }
}

const BodyMotion::Sample& BodyMotion::sample(double t, double* fraction, std::size_t* index) const {
  const double u = std::clamp(t, 0.0, duration_) / dt_;
  const std::size_t i = std::min(static_cast<std::size_t>(u), table_.size() - 2);
  *fraction = u - static_cast<double>(i);
  *index = i;
  return table_[i];
}

BodyState BodyMotion::at(double t) const {
  double f = 0.0;
  std::size_t i = 0;
  const Sample& a = sample(t, &f, &i);
  const Sample& b = table_[i + 1];
  return {SE2::interpolate(a.body, b.body, f), a.roll + f * (b.roll - a.roll),
          a.pitch + f * (b.pitch - a.pitch)};
}

SE2 BodyMotion::nominal(double t) const {
  double f = 0.0;
  std::size_t i = 0;
  const Sample& a = sample(t, &f, &i);
  return SE2::interpolate(a.nominal, table_[i + 1].nominal, f);
}

double BodyMotion::yaw_rate(double t) const {
  double f = 0.0;
  std::size_t i = 0;
  const Sample& a = sample(t, &f, &i);
  return normalize_angle(table_[i + 1].body.theta() - a.body.theta()) / dt_;
}

}  // namespace a1slam::sim
