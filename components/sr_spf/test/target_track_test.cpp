// The component's target track (target_track.hpp): the navigation origin's extrapolation and
// covariances, the order and validity rules of the measurements.
#include "target_track.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace ocp::spf {
namespace {

constexpr std::int64_t kS = 1'000'000'000;

TEST(NavigationOrigin, TheNewestFixAtOrBeforeTheMeasurementExtrapolatedWithItsVelocity) {
  NavigationOrigin o(1.5, 0.1, 3.0);
  TargetMeasurement m;
  EXPECT_FALSE(o.place(kS, m));  // no fix yet
  o.add_fix(kS, Eigen::Vector2d(100, 0), Eigen::Vector2d(0, 10));
  o.add_fix(2 * kS, Eigen::Vector2d(100, 10), Eigen::Vector2d(0, 10));
  ASSERT_TRUE(o.place(kS + kS / 5, m));  // 0.2 s after the first fix
  EXPECT_NEAR((m.uav_position_ne_m - Eigen::Vector2d(100, 2)).norm(), 0.0, 1e-12);
  EXPECT_EQ(m.origin_fix_id, kS);
  EXPECT_EQ(m.origin_fix_covariance_m2, 2.25 * Eigen::Matrix2d::Identity());
  const double sv = 0.1 * 0.2, sa = 0.5 * 3.0 * 0.04;
  EXPECT_NEAR(m.origin_white_covariance_m2(0, 0), sv * sv + sa * sa, 1e-15);
  EXPECT_EQ(m.origin_white_covariance_m2(0, 1), 0.0);
  ASSERT_TRUE(o.place(2 * kS, m));
  EXPECT_EQ(m.origin_fix_id, 2 * kS);
  EXPECT_EQ(m.origin_white_covariance_m2, Eigen::Matrix2d::Zero());
  EXPECT_FALSE(o.place(kS / 2, m));  // before every fix
}

TEST(NavigationOrigin, RepeatedAndNonFiniteFixesAreLeftOutAndTheHistoryIsBounded) {
  NavigationOrigin o(1.5, 0.1, 3.0);
  o.add_fix(kS, Eigen::Vector2d(0, 0), Eigen::Vector2d(0, 0));
  o.add_fix(kS, Eigen::Vector2d(50, 50), Eigen::Vector2d(0, 0));  // the same fix again
  o.add_fix(2 * kS, Eigen::Vector2d(std::nan(""), 0), Eigen::Vector2d(0, 0));
  TargetMeasurement m;
  ASSERT_TRUE(o.place(3 * kS, m));
  EXPECT_EQ(m.uav_position_ne_m, Eigen::Vector2d(0, 0));
  for (int i = 0; i < 40; ++i) o.add_fix((10 + i) * kS, Eigen::Vector2d(i, 0), Eigen::Vector2d(0, 0));
  EXPECT_FALSE(o.place(10 * kS, m));  // fell out of the history
  EXPECT_TRUE(o.place(49 * kS, m));
}

TEST(TargetTrack, MeasurementsOutOfOrderNonFiniteOrWithoutOriginAreLeftOut) {
  TargetTrackParams p;
  TargetTrack t(p);
  TargetMeasurement z{500.0, 0.3, Eigen::Vector2d::Zero()};
  StepReport r;
  EXPECT_EQ(t.add_measurement(kS, z, &r), TargetTrack::Outcome::kNoOrigin);
  t.add_fix(kS, Eigen::Vector2d(0, 0), Eigen::Vector2d(20, 0));
  EXPECT_EQ(t.add_measurement(kS, z, &r), TargetTrack::Outcome::kStepped);
  EXPECT_TRUE(t.initialized());
  EXPECT_EQ(t.time_ns(), kS);
  EXPECT_EQ(t.add_measurement(kS - 1, z, &r), TargetTrack::Outcome::kOutOfOrder);
  z.range_m = std::numeric_limits<double>::infinity();
  EXPECT_EQ(t.add_measurement(2 * kS, z, &r), TargetTrack::Outcome::kNonFinite);
}

TEST(TargetTrack, WithTheMessagesOriginNoFixIsNeededAndThePredictionMovesOn) {
  TargetTrackParams p;
  p.origin = TargetTrackParams::Origin::kMeasurement;
  TargetTrack t(p);
  StepReport r;
  ASSERT_EQ(t.add_measurement(kS, TargetMeasurement{1000.0, 0.0, Eigen::Vector2d(0, 0)}, &r),
            TargetTrack::Outcome::kStepped);
  const Eigen::Vector4d x0 = t.at(kS).state();
  EXPECT_NEAR(x0(0), 1000.0, 1e-6);
  EXPECT_NEAR(x0(1), 0.0, 1e-6);
  // The prediction is a copy: the track itself stays at its measurement time.
  const TargetTracker later = t.at(3 * kS);
  EXPECT_GT(later.sqrt_covariance()(0, 0), t.at(kS).sqrt_covariance()(0, 0));
  EXPECT_EQ(t.time_ns(), kS);
}

}  // namespace
}  // namespace ocp::spf
