// run_log.hpp: the ETA follows the recent rate of simulated time; durations
// read as a person would write them.
#include <gtest/gtest.h>

#include <cmath>

#include "sph/run_log.hpp"

namespace {

// Simulated time advances at 1 per wall second for 100 s, then at 10 per
// second (as a Sedov step grows when the shock slows). At wall 140 s,
// t = 500 of 1000, the window (the last fifth, 28 s) holds only the new
// rate: 50 s to go. The average since the start would have said 140 s.
TEST(EtaEstimator, FollowsTheRecentRateNotTheAverage) {
  sph::EtaEstimator eta;
  for (double wall = 0; wall <= 140.0 + 1e-9; wall += 0.1)
    eta.add(wall, wall <= 100 ? wall : 100 + 10 * (wall - 100));
  EXPECT_NEAR(eta.remaining(1000.0), 50.0, 0.5);
}

TEST(EtaEstimator, UnknownUntilTimeAdvancesAndZeroAtTheEnd) {
  sph::EtaEstimator eta;
  EXPECT_TRUE(std::isnan(eta.remaining(1.0)));
  eta.add(0.0, 0.0);
  eta.add(1.0, 0.0);
  EXPECT_TRUE(std::isnan(eta.remaining(1.0)));
  eta.add(2.0, 1.0);
  EXPECT_DOUBLE_EQ(eta.remaining(1.0), 0.0);
}

TEST(FormatDuration, SecondsMinutesHours) {
  EXPECT_EQ(sph::format_duration(4.24), "4.2s");
  EXPECT_EQ(sph::format_duration(65), "1m05s");
  EXPECT_EQ(sph::format_duration(7380), "2h03m");
  EXPECT_EQ(sph::format_duration(NAN), "?");
}

}  // namespace
