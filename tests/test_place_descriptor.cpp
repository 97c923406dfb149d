// Place descriptors: the same place in any rotation, its rotation told to a sector; other
// places less alike; saved cells read back; and, over a simulated run with laps, the most alike
// earlier place a revisit (eval places).
#include <gtest/gtest.h>

#include <numbers>

#include "a1slam/eval/places.hpp"
#include "a1slam/place_descriptor.hpp"
#include "a1slam/preprocess.hpp"
#include "a1slam/sim/simulator.hpp"
#include "scan_factory.hpp"

namespace a1slam {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

PlaceDescriptor place_at(const sim::World& world, const SE2& pose, unsigned seed = 1) {
  const Scan scan = test::static_scan(world, pose, 720, 0.01, 12.0, seed);
  return PlaceDescriptor(preprocess(scan, PreprocessSettings{}).points, PlaceDescriptorSettings{});
}

TEST(PlaceDescriptor, TheSamePlaceInAnyRotationAndTheRotationToASector) {
  const sim::World office = sim::office();
  const SE2 at(-6.0, 5.0, 0.3);
  const PlaceDescriptor here = place_at(office, at);
  ASSERT_FALSE(here.empty());
  for (const double turn_deg : {90.0, -150.0, 33.0, 180.0}) {
    const SE2 turned = at * SE2(0.0, 0.0, turn_deg * kDeg);
    const PlaceDescriptor there = place_at(office, turned, 2);
    EXPECT_NEAR(here.ring_distance(there), 0.0, 0.02) << turn_deg;
    const PlaceDescriptor::Comparison c = here.compare(there);
    EXPECT_LT(c.distance, 0.25) << turn_deg;
    // This place's heading in the turned one's frame is minus the turn.
    const double expected = at.between(turned).inverse().theta();
    EXPECT_NEAR(std::remainder(c.yaw - expected, 2 * std::numbers::pi), 0.0, 6.0 * kDeg)
        << turn_deg;
    EXPECT_NEAR(std::remainder(there.compare(here).yaw + expected, 2 * std::numbers::pi), 0.0,
                6.0 * kDeg)
        << turn_deg;
  }
}

TEST(PlaceDescriptor, TheSamePlaceRanksFirstAmongOthers) {
  const sim::World office = sim::office();
  // One quarter of the office (it is symmetric about both axes: a mirror image is no rotation,
  // but the far quarter turned by 180 deg would be the same place).
  const std::vector<SE2> poses{SE2(-6.0, 5.0, 0.0),  SE2(-3.0, 5.0, 1.0), SE2(-6.0, 1.5, -1.0),
                               SE2(-5.0, 3.0, -2.5), SE2(-1.0, 4.0, 2.0), SE2(-3.0, 2.0, 0.5)};
  std::vector<PlaceDescriptor> places;
  for (const SE2& p : poses)
    if (office.clearance(p.translation()) > 0.3) places.push_back(place_at(office, p));
  ASSERT_GE(places.size(), 4u);
  std::vector<const PlaceDescriptor*> pointers;
  for (const PlaceDescriptor& p : places) pointers.push_back(&p);
  std::size_t k = 0;
  for (const SE2& p : poses) {
    if (office.clearance(p.translation()) <= 0.3) continue;
    // 0.3 m away, turned by 100 deg: still most like its own place.
    const PlaceDescriptor query =
        place_at(office, p * SE2(0.2, -0.2, 0.0) * SE2(0.0, 0.0, 100 * kDeg), 3);
    const std::vector<PlaceMatch> ranked = closest_places(query, pointers, 3);
    ASSERT_EQ(ranked.size(), 3u);
    EXPECT_EQ(ranked.front().index, k) << "place " << k;
    EXPECT_LT(ranked.front().comparison.distance, ranked[1].comparison.distance);
    ++k;
  }
  EXPECT_TRUE(closest_places(PlaceDescriptor(), pointers, 3).empty());
}

TEST(PlaceDescriptor, SavedCellsReadBackAndBadOnesAreErrors) {
  const PlaceDescriptor here = place_at(sim::office(), SE2(-6.0, 5.0, 0.3));
  const PlaceDescriptor back =
      PlaceDescriptor::from_cells(here.rings(), here.sectors(), here.cells());
  EXPECT_EQ(back.cells(), here.cells());
  EXPECT_DOUBLE_EQ(back.ring_distance(here), 0.0);
  EXPECT_DOUBLE_EQ(back.compare(here).distance, 0.0);
  EXPECT_THROW(PlaceDescriptor::from_cells(3, 4, std::vector<std::uint8_t>(11)),
               std::invalid_argument);
  EXPECT_THROW(PlaceDescriptor::from_cells(1, 4, {0, 1, 2, 0}), std::invalid_argument);
  PlaceDescriptorSettings bad;
  bad.range = 0.0;
  try {
    validate(bad, "loop.place_");
    ADD_FAILURE() << "a zero range was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "loop.place_range must be > 0");
  }
  EXPECT_THROW(PlaceDescriptor({}, bad), std::invalid_argument);
}

TEST(PlaceRecall, OnSimulatedLapsTheMostAlikeEarlierPlaceIsARevisit) {
  sim::SimulationSettings s = sim::preset("office_loop");
  s.path.duration = 100.0;  // a lap takes 69 s: the rest revisits the first lap
  const sim::SimulatedRun run = sim::simulate(s);
  std::vector<eval::TimedPoints> scans;
  for (const Scan& scan : run.scans) scans.push_back(eval::timed_points(scan));
  const eval::PlaceRecallResult r = eval::place_recall(scans, run.ground_truth);
  EXPECT_GT(r.places, 100u);
  EXPECT_GT(r.revisits, 50u);
  EXPECT_LE(r.revisits, r.queries);
  EXPECT_GT(r.recall_among, 0.9);
  EXPECT_GT(r.recall_best, 0.6);
  EXPECT_LE(r.recall_at_precision, r.recall_best);
  // Places seen from far apart are not revisits: none is then found.
  eval::PlaceRecallSettings strict;
  strict.revisit_distance = 1e-6;
  EXPECT_EQ(eval::place_recall(scans, run.ground_truth, strict).best_right, 0u);
  EXPECT_THROW(eval::place_recall(scans, Trajectory({{-100.0, SE2()}})), std::invalid_argument);
}

}  // namespace
}  // namespace a1slam
