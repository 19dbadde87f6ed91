// Texture profile analysis (TPA) of a double-compression force-displacement-time curve,
// simulated or measured (docs/model.md §5). Everything is SI: m, N, s, J (1 mJ = 1 N mm).
//
// Segmentation: the downstrokes and upstrokes are found from the displacement signal
// (down = displacement increasing). z = 0 is where the first downstroke's force reaches the
// trigger; D1 = displacement at the end of the first downstroke minus that origin;
// D2 = D1 - z_2c where z_2c is where the second downstroke's force reaches it. Where is,
// by default, interpolated linearly between the last sample below the trigger and the first
// at or above it (TriggerPosition). Areas are trapezoidal integrals of F over displacement
// from the first sample at or above the trigger, split at sign changes with linear
// interpolation.
#pragma once

#include <cmath>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace pelletcal::core {

struct TpaCurve {
  std::vector<double> time_s;
  std::vector<double> displacement_m;  // probe travel, positive into the specimen
  std::vector<double> force_n;         // compression positive
};

enum class AreaConvention {
  kDownAndUp,     // A1, A2 = positive area of the whole cycle (Bourne 1978)
  kDownstrokeOnly // A1, A2 = positive area of the downstroke only (some instruments)
};

// Where a stroke reaches the trigger force. A sampled curve crosses it between two samples;
// taking the first sample at or above it reads the contact late by up to one sample spacing,
// which shortens D2 by up to that spacing: at 200 samples per 2 mm stroke 0.01 mm, a quarter
// of a dry pellet's 0.04 mm springiness (docs/model.md §5.1).
enum class TriggerPosition {
  kInterpolated,  // linear between the last sample below the trigger and the first at or above
  kSample         // the first sample at or above the trigger (what instrument software reports)
};

struct TpaAnalysisOptions {
  double trigger_force_n = 0.2;         // contact detection threshold, >= 0
  double fracturability_drop = 0.05;    // relative drop after a local maximum, in (0, 1); the
                                        // drop must also exceed trigger_force_n
  // Hardness is the maximum of the force averaged over windows of this length (the
  // instrument's sampling interval); 0 disables averaging. The raw maximum is also kept.
  double averaging_window_s = 0.0;
  AreaConvention areas = AreaConvention::kDownAndUp;
  TriggerPosition trigger_position = TriggerPosition::kInterpolated;
  bool IsValid(std::string* error) const;
};

constexpr double kNoValue = std::numeric_limits<double>::quiet_NaN();

struct TpaMetrics {
  double hardness_n = kNoValue;            // max force of cycle 1 (window-averaged if set)
  double hardness_raw_n = kNoValue;        // raw maximum sample
  double fracturability_n = kNoValue;      // first peak followed by a drop; NaN if none
  double area1_j = kNoValue, area2_j = kNoValue;  // positive work of cycle 1 and 2
  double adhesiveness_j = kNoValue;        // |negative area| of the first upstroke
  double cohesiveness = kNoValue;          // A2 / A1
  double d1_m = kNoValue, d2_m = kNoValue; // contact travel in cycles 1 and 2
  double springiness_m = kNoValue;         // D2 (Bourne; the paper's "elasticity")
  double springiness_ratio = kNoValue;     // D2 / D1
  double gumminess_n = kNoValue;           // hardness x cohesiveness (the paper's "tackiness")
  double chewiness_j = kNoValue;           // gumminess x D2 (N m)
  double chewiness_ratio_n = kNoValue;     // gumminess x D2/D1
  double resilience = kNoValue;            // positive area up1 / positive area down1
  double work_first_compression_j = kNoValue;  // positive area of down1 (W1)
};

struct TpaAnalysis {
  bool ok = false;
  std::string message = "AnalyzeTpa was not called.";
  TpaMetrics metrics;
};

TpaAnalysis AnalyzeTpa(const TpaCurve& curve, const TpaAnalysisOptions& options);

// Named metrics, so configs can say which simulated metric stands for a measured column.
// Names (SI value, unit for reports): hardness [N], hardness_raw [N], fracturability [N],
// area1 [mJ], area2 [mJ], adhesiveness [mJ], cohesiveness [-], d1 [mm], springiness [mm],
// springiness_ratio [-], gumminess [N], chewiness [mJ], chewiness_ratio [N], resilience [-],
// work_first_compression [mJ]; paper aliases: elasticity = springiness,
// tackiness = gumminess, paper_chewiness = area1 (docs/model.md §5.4).
struct MetricInfo {
  std::string_view name;
  std::string_view report_unit;    // "N", "mm", "mJ", "-"
  double report_scale;             // SI value * scale = report value
  double TpaMetrics::*field;
  // Measured on the second compression (A2, D2 and what is built on them): such a metric is
  // only as quasi-static as that stroke (QuasiStaticCriteria::judge_second_compression).
  bool second_compression = false;
  // What the number is, for a reader of a report: e.g. area1 is "first-cycle work A1
  // (down- and upstroke; the paper's 'chewiness')".
  std::string_view label = {};
};
const std::vector<MetricInfo>& TpaMetricTable();            // canonical names only
const MetricInfo* FindMetric(std::string_view name);          // canonical or alias; nullptr if unknown

}  // namespace pelletcal::core
