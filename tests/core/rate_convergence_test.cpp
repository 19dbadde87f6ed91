// Plate-speed convergence on the reference pellet (reference 3.4): halving the default
// plate speed changes hardness and the work of the first compression by less than 3 %, and
// the default run passes the quasi-static checks.
#include <gtest/gtest.h>

#include <cmath>

#include "pelletcal/core/simulate.h"

namespace pelletcal::core::testing {
namespace {

TEST(RateConvergence, HalvingThePlateSpeedChangesHardnessAndWorkByLessThan3Percent) {
  SimulationConfig config;
  config.pellet = SamplePelletPreset();
  const SimulationResult fast = RunTpaSimulation(config);
  ASSERT_EQ(fast.status, RunStatus::kCompleted) << fast.message;
  config.tpa.plate_speed_m_s *= 0.5;
  const SimulationResult slow = RunTpaSimulation(config);
  ASSERT_EQ(slow.status, RunStatus::kCompleted) << slow.message;

  const TpaMetrics& a = fast.tpa.metrics;
  const TpaMetrics& b = slow.tpa.metrics;
  EXPECT_NEAR(a.hardness_n, b.hardness_n, 0.03 * b.hardness_n);
  EXPECT_NEAR(a.work_first_compression_j, b.work_first_compression_j,
              0.03 * b.work_first_compression_j);

  // Quasi-static evidence of the default run (reference 3.4 thresholds).
  EXPECT_LT(fast.quasi_static.inertial_number, 1e-3);
  EXPECT_LT(fast.quasi_static.force_imbalance, 0.02);
  EXPECT_LT(fast.quasi_static.kinetic_to_work_ratio, 0.01);
}

}  // namespace
}  // namespace pelletcal::core::testing
