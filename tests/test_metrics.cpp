#include <gtest/gtest.h>

#include <numbers>

#include "a1slam/eval/metrics.hpp"

namespace a1slam::eval {
namespace {

Trajectory wavy(std::size_t n) {
  Trajectory t;
  for (std::size_t i = 0; i < n; ++i) {
    const double s = static_cast<double>(i) * 0.1;
    t.push_back(s, SE2(s, std::sin(s), 0.3 * s));
  }
  return t;
}

Trajectory transformed(const Trajectory& t, const SE2& motion, double time_offset = 0.0) {
  Trajectory out;
  for (const auto& p : t.poses()) out.push_back(p.time + time_offset, motion * p.pose);
  return out;
}

TEST(Metrics, SummaryStatistics) {
  const ErrorStats s = summarize({3.0, 1.0, 2.0, 4.0});
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(30.0 / 4));
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 4.0);
  EXPECT_NEAR(s.std, std::sqrt(1.25), 1e-12);
}

TEST(Metrics, IdenticalTrajectoriesHaveZeroError) {
  const Trajectory t = wavy(50);
  const ApeResult r = ape(t, t);
  EXPECT_EQ(r.translation.count, 50u);
  EXPECT_NEAR(r.translation.max, 0.0, 1e-12);
  const RpeResult p = rpe(t, t, 1, DeltaUnit::frames);
  EXPECT_NEAR(p.translation.max, 0.0, 1e-12);
}

TEST(Metrics, AlignmentRecoversAKnownRigidTransform) {
  const Trajectory t = wavy(60);
  const SE2 motion(3.0, -2.0, 1.1);
  const ApeResult r = ape(t, transformed(t, motion));
  EXPECT_NEAR(r.translation.max, 0.0, 1e-9);
  EXPECT_NEAR(r.rotation.max, 0.0, 1e-7);
  const SE2 expected = motion.inverse();
  EXPECT_NEAR(r.alignment.x(), expected.x(), 1e-9);
  EXPECT_NEAR(r.alignment.y(), expected.y(), 1e-9);
  EXPECT_NEAR(r.alignment.theta(), expected.theta(), 1e-9);
  // Relative errors do not depend on a global transform at all.
  EXPECT_NEAR(rpe(t, transformed(t, motion), 5, DeltaUnit::frames).translation.max, 0.0, 1e-9);
}

TEST(Metrics, Sim2AlignmentRecoversAKnownScaleWhereSe2LeavesItAsError) {
  // The estimate: the reference's path 4 % smaller, then moved.
  const Trajectory reference = wavy(60);
  const SE2 motion(3.0, -2.0, 1.1);
  Trajectory estimate;
  for (const auto& p : reference.poses())
    estimate.push_back(p.time, motion * SE2(0.96 * p.pose.x(), 0.96 * p.pose.y(), p.pose.theta()));
  const ApeResult sim2 = ape(reference, estimate, 0.01, Alignment::sim2);
  EXPECT_NEAR(sim2.scale, 1.0 / 0.96, 1e-9);
  EXPECT_NEAR(sim2.translation.max, 0.0, 1e-9);
  EXPECT_NEAR(sim2.rotation.max, 0.0, 1e-7);
  const ApeResult se2 = ape(reference, estimate, 0.01, Alignment::se2);
  EXPECT_DOUBLE_EQ(se2.scale, 1.0);
  EXPECT_GT(se2.translation.rmse, 0.05);  // 4 % of a path spanning 6 m by 2 m
  // Rigidly moved, the scale found is one.
  EXPECT_NEAR(ape(reference, transformed(reference, motion), 0.01, Alignment::sim2).scale, 1.0,
              1e-9);
}

TEST(Metrics, Sim2AlignmentOfPosesAtOnePointIsAnError) {
  Trajectory reference, estimate;
  for (int i = 0; i < 5; ++i) {
    reference.push_back(i, SE2(i, 0, 0));
    estimate.push_back(i, SE2(1, 1, 0.1 * i));
  }
  EXPECT_THROW(ape(reference, estimate, 0.01, Alignment::sim2), std::invalid_argument);
  EXPECT_NO_THROW(ape(reference, estimate, 0.01, Alignment::se2));
  EXPECT_EQ(alignment_named("sim2"), Alignment::sim2);
  EXPECT_THROW(alignment_named("sim3"), std::invalid_argument);
}

TEST(Metrics, ShiftedCopyWithoutAlignmentHasTheShiftAsError) {
  const Trajectory t = wavy(40);
  const ApeResult r = ape(t, transformed(t, SE2(0.3, 0.4, 0.0)), 0.01, Alignment::none);
  EXPECT_NEAR(r.translation.rmse, 0.5, 1e-12);
  EXPECT_NEAR(r.translation.min, 0.5, 1e-12);
}

TEST(Metrics, HandComputedScaleErrorMatchesEvoDefinitions) {
  // Reference walks x = i, the estimate x = 1.1 i (10 % scale error), heading 0.
  Trajectory ref, est;
  for (int i = 0; i < 11; ++i) {
    ref.push_back(i, SE2(i, 0, 0));
    est.push_back(i, SE2(1.1 * i, 0, 0));
  }
  // evo RPE: E = (Q_i⁻¹ Q_j)⁻¹ (P_i⁻¹ P_j): 0.1 m per frame, 0.2 m over two frames.
  EXPECT_NEAR(rpe(ref, est, 1, DeltaUnit::frames).translation.mean, 0.1, 1e-12);
  EXPECT_NEAR(rpe(ref, est, 2, DeltaUnit::frames).translation.mean, 0.2, 1e-12);
  EXPECT_NEAR(rpe(ref, est, 3.0, DeltaUnit::meters).translation.mean, 0.3, 1e-12);
  // evo APE without alignment: errors 0.1 i, i = 0..10 → rmse sqrt(0.01 · 385 / 11).
  EXPECT_NEAR(ape(ref, est, 0.01, Alignment::none).translation.rmse, std::sqrt(0.35), 1e-12);
}

TEST(Metrics, AssociationRespectsMaxDt) {
  const Trajectory t = wavy(30);
  EXPECT_EQ(associate(t, transformed(t, SE2(), 0.004), 0.005).size(), 30u);
  EXPECT_EQ(associate(t, transformed(t, SE2(), 0.02), 0.005).size(), 0u);
  EXPECT_THROW(ape(t, transformed(t, SE2(), 0.05)), std::invalid_argument);
}

TEST(Metrics, TrackingCountsThePairsWhoseMotionIsWrong) {
  const Trajectory reference = wavy(50);
  // The same path seen from another frame (tracking needs no alignment), with pose 20 jumping
  // 0.3 m away and back: the two pairs around it are bad, and a 3° twist from pose 40 on
  // makes one more.
  const SE2 frame(5.0, -2.0, 1.0);
  Trajectory estimate;
  for (std::size_t i = 0; i < reference.size(); ++i) {
    SE2 pose = frame * reference[i].pose;
    if (i == 20) pose = pose * SE2(0.3, 0.0, 0.0);
    if (i >= 40) pose = pose * SE2(0.0, 0.0, 3.0 * std::numbers::pi / 180);
    estimate.push_back(reference[i].time, pose);
  }
  const TrackingResult r = tracking(reference, estimate);
  EXPECT_EQ(r.pairs, 49u);
  EXPECT_EQ(r.bad, 3u);
  EXPECT_NEAR(r.bad_share, 3.0 / 49.0, 1e-12);
  EXPECT_NEAR(r.worst.translation_error, 0.3, 1e-9);
  EXPECT_TRUE(r.list[19].bad && r.list[20].bad && r.list[39].bad);
  EXPECT_FALSE(r.list[21].bad);
  EXPECT_EQ(tracking(reference, estimate, 0.5, 5.0).bad, 0u);
  EXPECT_THROW(tracking(reference, estimate, 0.0, 2.0), std::invalid_argument);
  EXPECT_THROW(tracking(reference, transformed(reference, SE2(), 100.0)), std::invalid_argument);
}

TEST(Metrics, TrackingTellsWhatEachBadPairGotWrong) {
  // A straight walk, 0.5 m a step, standing still between poses 16 and 17. The estimate is
  // the reference with its tail moved rigidly from a few poses on: only the pair into each
  // such pose is wrong, and by a known fault.
  Trajectory reference;
  for (int i = 0; i < 20; ++i)
    reference.push_back(i, SE2(0.5 * std::min(i, 16) + 0.5 * std::max(i - 17, 0), 0.0, 0.0));
  const auto turned_about = [](const SE2& at, double deg) {
    return SE2(at.x(), at.y(), 0.0) * SE2(0.0, 0.0, deg * std::numbers::pi / 180) *
           SE2(-at.x(), -at.y(), 0.0);
  };
  const std::vector<std::pair<int, SE2>> moves = {
      {3, turned_about(reference[3].pose, 3.0)},  // turned 3° where it did not
      {7, SE2(-0.2, 0.0, 0.0)},                   // 0.3 m where the robot went 0.5
      {10, SE2(0.2, 0.0, 0.0)},                   // 0.7 m
      {13, SE2(0.0, 0.2, 0.0)},                   // 0.2 m to the side
      {17, SE2(0.15, 0.0, 0.0)},                  // moved while the robot stood
  };
  Trajectory estimate;
  SE2 tail;
  for (std::size_t i = 0; i < reference.size(); ++i) {
    for (const auto& [from, move] : moves)
      if (static_cast<int>(i) == from) tail = move * tail;
    estimate.push_back(reference[i].time, tail * reference[i].pose);
  }
  const TrackingResult r = tracking(reference, estimate);
  EXPECT_EQ(r.bad, 5u);
  EXPECT_EQ(r.faults.turn, 1u);
  EXPECT_EQ(r.faults.short_step, 1u);
  EXPECT_EQ(r.faults.long_step, 2u);
  EXPECT_EQ(r.faults.sideways, 1u);
  EXPECT_EQ(r.list[2].fault, TrackingFault::turn);
  EXPECT_EQ(r.list[6].fault, TrackingFault::short_step);
  EXPECT_EQ(r.list[9].fault, TrackingFault::long_step);
  EXPECT_EQ(r.list[12].fault, TrackingFault::sideways);
  EXPECT_EQ(r.list[16].fault, TrackingFault::long_step);
  EXPECT_EQ(r.list[5].fault, TrackingFault::none);
  EXPECT_STREQ(to_string(r.list[6].fault), "short");
  EXPECT_EQ(r.faults.describe(), "turn 1, short 1, long 2, sideways 1");
  // Under a bound of 5°, the 3° turn is no fault at all.
  EXPECT_EQ(tracking(reference, estimate, 0.1, 5.0).faults.turn, 0u);
}

TEST(Metrics, RelationsKnownError) {
  Trajectory est;
  est.push_back(0.0, SE2(0, 0, 0));
  est.push_back(1.0, SE2(1.0, 0.1, 0.0));
  est.push_back(2.0, SE2(2.0, 0.1, std::numbers::pi / 180));
  const std::vector<Relation> rel{{0.0, 1.0, SE2(1.0, 0.0, 0.0)},
                                  {1.0, 2.0, SE2(1.0, 0.0, 0.0)},
                                  {5.0, 6.0, SE2(1.0, 0.0, 0.0)}};
  const RelationResult r = relations(rel, est);
  EXPECT_EQ(r.used, 2u);
  EXPECT_EQ(r.missing, 1u);
  EXPECT_NEAR(r.translation_mean, 0.05, 1e-12);  // 0.1 and 0
  EXPECT_NEAR(r.translation_sq_mean, 0.005, 1e-12);
  EXPECT_NEAR(r.rotation_mean, 0.5, 1e-9);  // 0 and 1 deg
  EXPECT_NEAR(r.rotation_std, 0.5, 1e-9);
}

}  // namespace
}  // namespace a1slam::eval
