#include "a1slam/place_descriptor.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "settings_check.hpp"

namespace a1slam {

void validate(const PlaceDescriptorSettings& s, const char* prefix) {
  const auto require = [prefix](bool ok, const char* field, const char* rule) {
    settings_check::require(ok, (std::string(prefix) + field).c_str(), rule);
  };
  require(s.rings >= 1 && s.rings <= 200, "rings", "must be between 1 and 200");
  require(s.sectors >= 4 && s.sectors <= 720, "sectors", "must be between 4 and 720");
  require(settings_check::positive(s.range), "range", "must be > 0");
}

PlaceDescriptor::PlaceDescriptor(const std::vector<Eigen::Vector2d>& points,
                                 const PlaceDescriptorSettings& settings)
    : rings_(settings.rings), sectors_(settings.sectors) {
  validate(settings, "");
  cells_.assign(static_cast<std::size_t>(rings_) * sectors_, 0);
  const double ring_width = settings.range / rings_;
  const double sector_width = 2.0 * std::numbers::pi / sectors_;
  for (const Eigen::Vector2d& p : points) {
    const double range = p.norm();
    if (!(range < settings.range)) continue;  // NaN too
    const int ring = std::min(rings_ - 1, static_cast<int>(range / ring_width));
    const double bearing = std::atan2(p.y(), p.x()) + std::numbers::pi;  // 0..2 pi
    const int sector = std::min(sectors_ - 1, static_cast<int>(bearing / sector_width));
    cells_[static_cast<std::size_t>(ring) * sectors_ + sector] = 1;
  }
  count();
}

PlaceDescriptor PlaceDescriptor::from_cells(int rings, int sectors,
                                            std::vector<std::uint8_t> cells) {
  if (rings < 1 || sectors < 1 ||
      cells.size() != static_cast<std::size_t>(rings) * static_cast<std::size_t>(sectors))
    throw std::invalid_argument("place descriptor of " + std::to_string(cells.size()) +
                                " cells is not " + std::to_string(rings) + " rings by " +
                                std::to_string(sectors) + " sectors");
  if (std::any_of(cells.begin(), cells.end(), [](std::uint8_t c) { return c > 1; }))
    throw std::invalid_argument("place descriptor cell neither 0 nor 1");
  PlaceDescriptor d;
  d.rings_ = rings;
  d.sectors_ = sectors;
  d.cells_ = std::move(cells);
  d.count();
  return d;
}

void PlaceDescriptor::count() {
  ring_key_.assign(static_cast<std::size_t>(rings_), 0.0f);
  occupied_ = 0;
  for (int r = 0; r < rings_; ++r) {
    int in_ring = 0;
    for (int s = 0; s < sectors_; ++s)
      in_ring += cells_[static_cast<std::size_t>(r) * sectors_ + s];
    ring_key_[r] = static_cast<float>(in_ring) / static_cast<float>(sectors_);
    occupied_ += in_ring;
  }
}

double PlaceDescriptor::ring_distance(const PlaceDescriptor& other) const {
  if (other.rings_ != rings_ || rings_ == 0) return 1.0;
  double sum = 0.0;
  for (int r = 0; r < rings_; ++r) sum += std::abs(ring_key_[r] - other.ring_key_[r]);
  return sum / rings_;
}

PlaceDescriptor::Comparison PlaceDescriptor::compare(const PlaceDescriptor& other) const {
  Comparison best;
  if (other.rings_ != rings_ || other.sectors_ != sectors_ || empty() || other.empty()) return best;
  int most_shared = -1;
  int best_shift = 0;
  for (int shift = 0; shift < sectors_; ++shift) {
    int shared = 0;
    for (int r = 0; r < rings_; ++r) {
      const std::uint8_t* mine = &cells_[static_cast<std::size_t>(r) * sectors_];
      const std::uint8_t* theirs = &other.cells_[static_cast<std::size_t>(r) * sectors_];
      for (int s = 0; s < sectors_; ++s) shared += mine[s] & theirs[(s + shift) % sectors_];
    }
    if (shared > most_shared) {
      most_shared = shared;
      best_shift = shift;
    }
  }
  // Sector s here is sector s + shift there: `other` turned by shift sectors looks like this.
  best.distance = 1.0 - most_shared / std::sqrt(static_cast<double>(occupied_) * other.occupied_);
  const double turn = 2.0 * std::numbers::pi * best_shift / sectors_;
  best.yaw = std::remainder(turn, 2.0 * std::numbers::pi);
  return best;
}

std::vector<PlaceMatch> closest_places(const PlaceDescriptor& query,
                                       const std::vector<const PlaceDescriptor*>& places,
                                       std::size_t count) {
  // Comparing in every rotation costs sectors² × rings; the ring key, rings. Four times as
  // many as wanted, and at least 64, go on to the full comparison: the ring key alone ranks
  // poorly (it cannot tell a room from its mirror image) but rarely misses by that much.
  constexpr std::size_t kShortlistFactor = 4;
  constexpr std::size_t kShortlistMin = 64;
  std::vector<std::pair<double, std::size_t>> by_ring;
  if (query.empty()) return {};
  for (std::size_t i = 0; i < places.size(); ++i)
    if (!places[i]->empty()) by_ring.emplace_back(query.ring_distance(*places[i]), i);
  const std::size_t shortlist =
      std::min(by_ring.size(), std::max(kShortlistMin, kShortlistFactor * count));
  std::partial_sort(by_ring.begin(), by_ring.begin() + static_cast<std::ptrdiff_t>(shortlist),
                    by_ring.end());
  std::vector<PlaceMatch> matches;
  for (std::size_t k = 0; k < shortlist; ++k)
    matches.push_back({by_ring[k].second, query.compare(*places[by_ring[k].second])});
  std::sort(matches.begin(), matches.end(), [](const PlaceMatch& a, const PlaceMatch& b) {
    return a.comparison.distance < b.comparison.distance;
  });
  if (matches.size() > count) matches.resize(count);
  return matches;
}

}  // namespace a1slam
