// Texture profile analysis of a double-compression curve (docs/model.md §5).
//
// The analysis is a pure function of the sampled curve: segment the strokes from the
// displacement signal, locate the trigger samples, then integrate force over displacement
// per stroke. Everything is SI.
#include "pelletcal/core/tpa_analysis.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "pelletcal/base/format.h"

namespace pelletcal::core {
namespace {

// A stroke reversal is accepted once the probe has moved back by this fraction of the total
// displacement range from the running extreme. The hysteresis keeps sensor noise and
// backlash (micrometres on a millimetre stroke) from being read as extra strokes, while any
// real TPA reversal (the whole stroke) passes it easily.
constexpr double kReversalFraction = 0.01;

std::string Num(double value) { return base::SignificantNumber(value, 6); }

// Sample indices of the strokes. Consecutive strokes share their turning sample:
// down1 = [down1_begin, down1_end], up1 = [down1_end, down2_begin],
// down2 = [down2_begin, down2_end], up2 = [down2_end, up2_end].
struct Strokes {
  std::size_t down1_begin = 0, down1_end = 0;
  std::size_t down2_begin = 0, down2_end = 0;
  std::size_t up2_end = 0;
};

// Turning points by hysteresis on the displacement: the first sample of the running extreme
// becomes the turning point once the signal has moved back by `reversal`. Leading upward
// motion (a probe that first retracts) is skipped: down1 starts at the lowest displacement
// reached before the first real downstroke.
bool FindStrokes(const std::vector<double>& z, double reversal, Strokes* strokes, std::string* error) {
  const std::size_t n = z.size();
  // Phases: 0 seek start of down1, 1 in down1, 2 in up1, 3 in down2, 4 in up2.
  int phase = 0;
  std::size_t extreme = 0;
  for (std::size_t i = 1; i < n; ++i) {
    const bool descending_phase = phase == 1 || phase == 3;  // probe moving into the sample
    if (descending_phase) {
      if (z[i] > z[extreme]) {
        extreme = i;
      } else if (z[i] < z[extreme] - reversal) {
        if (phase == 1) strokes->down1_end = extreme;
        else strokes->down2_end = extreme;
        ++phase;
        extreme = i;
      }
    } else {
      if (z[i] < z[extreme]) {
        extreme = i;
      } else if (z[i] > z[extreme] + reversal) {
        if (phase == 0) {
          strokes->down1_begin = extreme;
        } else if (phase == 2) {
          strokes->down2_begin = extreme;
        } else {  // phase 4: a third compression starts; the TPA uses the first two only.
          strokes->up2_end = extreme;
          return true;
        }
        ++phase;
        extreme = i;
      }
    }
  }
  switch (phase) {
    case 0:
      *error = "the displacement never increases: the curve has no compression stroke";
      return false;
    case 1:
    case 2:
      *error = "the curve has only one compression stroke; a TPA needs two";
      return false;
    case 3:  // ends during the second downstroke
      strokes->down2_end = extreme;
      strokes->up2_end = n - 1;
      return true;
    default:
      strokes->up2_end = n - 1;
      return true;
  }
}

struct SignedAreas {
  double positive_j = 0.0;  // work done while the force is compressive
  double negative_j = 0.0;  // <= 0 for adhesive (tensile) force
};

// Trapezoidal integral of F over displacement on samples [begin, end]. `direction` is +1 on
// a downstroke and -1 on an upstroke, so that positive force counts as positive area on both
// (the force-time picture of Bourne 1978); signed increments let noise jitter cancel instead
// of accumulating. Intervals where F changes sign are split at the linearly interpolated
// zero, which makes the result exact for force piecewise linear in displacement.
SignedAreas IntegrateStroke(const TpaCurve& c, std::size_t begin, std::size_t end, double direction) {
  SignedAreas a;
  for (std::size_t i = begin; i < end; ++i) {
    const double f0 = c.force_n[i], f1 = c.force_n[i + 1];
    const double dz = direction * (c.displacement_m[i + 1] - c.displacement_m[i]);
    if (f0 >= 0.0 && f1 >= 0.0) {
      a.positive_j += 0.5 * (f0 + f1) * dz;
    } else if (f0 <= 0.0 && f1 <= 0.0) {
      a.negative_j += 0.5 * (f0 + f1) * dz;
    } else {
      const double s = f0 / (f0 - f1);  // fraction of the interval before the zero crossing
      const double part0 = 0.5 * f0 * s * dz, part1 = 0.5 * f1 * (1.0 - s) * dz;
      if (f0 > 0.0) {
        a.positive_j += part0;
        a.negative_j += part1;
      } else {
        a.negative_j += part0;
        a.positive_j += part1;
      }
    }
  }
  return a;
}

// Force averaged over [t - w/2, t + w/2] (clipped to the record) at every sample, from the
// running trapezoidal integral of F(t): exact for force piecewise linear in time, and
// independent of where an instrument's sampling windows would have started.
std::vector<double> WindowAverage(const std::vector<double>& t, const std::vector<double>& f, double window_s) {
  const std::size_t n = t.size();
  std::vector<double> cumulative(n, 0.0);
  for (std::size_t i = 1; i < n; ++i) cumulative[i] = cumulative[i - 1] + 0.5 * (f[i] + f[i - 1]) * (t[i] - t[i - 1]);
  auto integral_to = [&](double time) {
    if (time <= t.front()) return 0.0;
    if (time >= t.back()) return cumulative.back();
    const std::size_t k = static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), time) - t.begin()) - 1;
    const double dt = time - t[k];
    const double f_at = f[k] + (f[k + 1] - f[k]) * dt / (t[k + 1] - t[k]);
    return cumulative[k] + 0.5 * (f[k] + f_at) * dt;
  };
  std::vector<double> averaged(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double lo = std::max(t[i] - 0.5 * window_s, t.front());
    const double hi = std::min(t[i] + 0.5 * window_s, t.back());
    averaged[i] = hi > lo ? (integral_to(hi) - integral_to(lo)) / (hi - lo) : f[i];
  }
  return averaged;
}

bool CheckCurve(const TpaCurve& c, std::string* error) {
  const std::size_t n = c.time_s.size();
  if (c.displacement_m.size() != n || c.force_n.size() != n) {
    *error = "time, displacement and force have different lengths (" + std::to_string(n) + ", " +
             std::to_string(c.displacement_m.size()) + ", " + std::to_string(c.force_n.size()) + ")";
    return false;
  }
  if (n < 4) {
    *error = "the curve has " + std::to_string(n) + " samples; a double compression needs at least 4";
    return false;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const char* bad = !std::isfinite(c.time_s[i])           ? "time"
                      : !std::isfinite(c.displacement_m[i]) ? "displacement"
                      : !std::isfinite(c.force_n[i])        ? "force"
                                                            : nullptr;
    if (bad != nullptr) {
      *error = std::string("sample ") + std::to_string(i) + " has a non-finite " + bad;
      return false;
    }
    if (i > 0 && !(c.time_s[i] > c.time_s[i - 1])) {
      *error = "time is not strictly increasing at sample " + std::to_string(i) + " (" + Num(c.time_s[i - 1]) +
               " s then " + Num(c.time_s[i]) + " s)";
      return false;
    }
  }
  return true;
}

}  // namespace

bool TpaAnalysisOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& message) {
    if (error != nullptr) *error = message;
    return false;
  };
  if (!(std::isfinite(trigger_force_n) && trigger_force_n >= 0.0))
    return fail("trigger_force_n = " + Num(trigger_force_n) + " must be finite and >= 0");
  if (!(fracturability_drop > 0.0 && fracturability_drop < 1.0))
    return fail("fracturability_drop = " + Num(fracturability_drop) + " must be in (0, 1)");
  if (!(std::isfinite(averaging_window_s) && averaging_window_s >= 0.0))
    return fail("averaging_window_s = " + Num(averaging_window_s) + " must be finite and >= 0");
  if (areas != AreaConvention::kDownAndUp && areas != AreaConvention::kDownstrokeOnly)
    return fail("areas = " + std::to_string(static_cast<int>(areas)) + " is not an AreaConvention");
  if (trigger_position != TriggerPosition::kInterpolated && trigger_position != TriggerPosition::kSample)
    return fail("trigger_position = " + std::to_string(static_cast<int>(trigger_position)) + " is not a TriggerPosition");
  return true;
}

TpaAnalysis AnalyzeTpa(const TpaCurve& curve, const TpaAnalysisOptions& options) {
  TpaAnalysis result;
  std::string error;
  if (!options.IsValid(&error) || !CheckCurve(curve, &error)) {
    result.message = error;
    return result;
  }
  const std::vector<double>& z = curve.displacement_m;
  const std::vector<double>& f = curve.force_n;
  const auto [z_min, z_max] = std::minmax_element(z.begin(), z.end());
  const double range = *z_max - *z_min;
  if (!(range > 0.0)) {
    result.message = "the displacement never changes: the curve has no compression stroke";
    return result;
  }
  Strokes s;
  if (!FindStrokes(z, kReversalFraction * range, &s, &error)) {
    result.message = error;
    return result;
  }

  const double trigger = options.trigger_force_n;
  std::size_t trigger1 = s.down1_end + 1;
  for (std::size_t i = s.down1_begin; i <= s.down1_end; ++i) {
    if (f[i] >= trigger) {
      trigger1 = i;
      break;
    }
  }
  if (trigger1 > s.down1_end) {
    result.message = "the force never reaches the trigger force " + Num(trigger) + " N during the first compression";
    return result;
  }
  const bool interpolate = options.trigger_position == TriggerPosition::kInterpolated;
  TpaMetrics& m = result.metrics;
  // z where the stroke starting at `begin` reaches the trigger, `at` being its first sample at
  // or above it.
  auto trigger_z = [&](std::size_t begin, std::size_t at) {
    if (!interpolate || at == begin || !(f[at - 1] < trigger) || f[at] == trigger) return z[at];
    return z[at - 1] + (trigger - f[at - 1]) / (f[at] - f[at - 1]) * (z[at] - z[at - 1]);
  };
  const double z_trigger1 = trigger_z(s.down1_begin, trigger1);
  m.d1_m = z[s.down1_end] - z_trigger1;
  if (!(m.d1_m > 0.0)) {
    result.message = "the probe does not move after reaching the trigger force in the first compression";
    return result;
  }
  // No contact in the second compression (the specimen fell apart or did not recover):
  // springiness and the second-cycle work are zero rather than undefined.
  std::size_t trigger2 = s.down2_end + 1;
  for (std::size_t i = s.down2_begin; i <= s.down2_end; ++i) {
    if (f[i] >= trigger) {
      trigger2 = i;
      break;
    }
  }
  const bool second_contact = trigger2 <= s.down2_end;

  const SignedAreas down1 = IntegrateStroke(curve, trigger1, s.down1_end, +1.0);
  const SignedAreas up1 = IntegrateStroke(curve, s.down1_end, s.down2_begin, -1.0);
  SignedAreas down2, up2;
  if (second_contact) {
    down2 = IntegrateStroke(curve, trigger2, s.down2_end, +1.0);
    up2 = IntegrateStroke(curve, s.down2_end, s.up2_end, -1.0);
  }
  if (!(down1.positive_j > 0.0)) {
    result.message = "the first compression does no positive work";
    return result;
  }

  // Hardness over cycle 1 (both strokes; the peak is normally at or before maximum
  // compression, but a viscous specimen can keep loading just after the reversal).
  const std::vector<double> smoothed =
      options.averaging_window_s > 0.0 ? WindowAverage(curve.time_s, f, options.averaging_window_s) : f;
  m.hardness_raw_n = *std::max_element(f.begin() + static_cast<std::ptrdiff_t>(trigger1),
                                       f.begin() + static_cast<std::ptrdiff_t>(s.down2_begin) + 1);
  m.hardness_n = *std::max_element(smoothed.begin() + static_cast<std::ptrdiff_t>(trigger1),
                                   smoothed.begin() + static_cast<std::ptrdiff_t>(s.down2_begin) + 1);

  // Fracturability: the running peak of down1 once the force has fallen below it by the
  // relative threshold, still on the downstroke. The drop must also exceed the trigger force:
  // the trigger is the force resolution the test declares, and near contact a few tenths of
  // a newton of noise are a large relative drop (instrument software likewise sets an
  // absolute peak threshold). Uses the averaged force when averaging is on.
  double peak = smoothed[trigger1];
  for (std::size_t i = trigger1 + 1; i <= s.down1_end; ++i) {
    if (smoothed[i] > peak) {
      peak = smoothed[i];
    } else if (peak - smoothed[i] > std::max(options.fracturability_drop * peak, trigger)) {
      m.fracturability_n = peak;
      break;
    }
  }

  const bool down_and_up = options.areas == AreaConvention::kDownAndUp;
  m.work_first_compression_j = down1.positive_j;
  m.area1_j = down1.positive_j + (down_and_up ? up1.positive_j : 0.0);
  m.area2_j = down2.positive_j + (down_and_up ? up2.positive_j : 0.0);
  m.adhesiveness_j = std::abs(up1.negative_j);
  m.cohesiveness = m.area2_j / m.area1_j;
  m.resilience = up1.positive_j / down1.positive_j;
  // D2 is the travel in contact during the second downstroke. At the first sample the old
  // formula D1 - (z_2c - z_origin) is kept bit for bit; interpolated, it is measured to the
  // second stroke's own turn, which the second bite's dense sampling resolves, while the
  // first turn may fall between two regular samples when the sampling interval does not
  // divide the stroke time.
  if (second_contact) {
    m.d2_m = interpolate ? z[s.down2_end] - trigger_z(s.down2_begin, trigger2) : m.d1_m - (z[trigger2] - z[trigger1]);
  } else {
    m.d2_m = 0.0;
  }
  m.springiness_m = m.d2_m;
  m.springiness_ratio = m.d2_m / m.d1_m;
  m.gumminess_n = m.hardness_n * m.cohesiveness;
  m.chewiness_j = m.gumminess_n * m.springiness_m;
  m.chewiness_ratio_n = m.gumminess_n * m.springiness_ratio;
  result.ok = true;
  result.message = second_contact ? "ok"
                                   : "no contact in the second compression (force below the trigger): D2 and A2 are 0";
  return result;
}

const std::vector<MetricInfo>& TpaMetricTable() {
  static const std::vector<MetricInfo> table = {
      {"hardness", "N", 1.0, &TpaMetrics::hardness_n, false, "hardness (peak force of the first compression, averaged)"},
      {"hardness_raw", "N", 1.0, &TpaMetrics::hardness_raw_n, false, "hardness, raw sample peak"},
      {"fracturability", "N", 1.0, &TpaMetrics::fracturability_n, false, "fracturability (first significant force drop)"},
      {"area1", "mJ", 1e3, &TpaMetrics::area1_j, false, "first-cycle work A1 (down- and upstroke of the first compression; the paper's 'chewiness')"},
      {"area2", "mJ", 1e3, &TpaMetrics::area2_j, true, "second-cycle work A2"},
      {"adhesiveness", "mJ", 1e3, &TpaMetrics::adhesiveness_j, false, "adhesiveness (negative work after the first compression)"},
      {"cohesiveness", "-", 1.0, &TpaMetrics::cohesiveness, true, "cohesiveness A2 / A1"},
      {"d1", "mm", 1e3, &TpaMetrics::d1_m, false, "first-compression distance D1"},
      {"springiness", "mm", 1e3, &TpaMetrics::springiness_m, true, "springiness D2 (the paper's 'elasticity')"},
      {"springiness_ratio", "-", 1.0, &TpaMetrics::springiness_ratio, true, "springiness ratio D2 / D1"},
      {"gumminess", "N", 1.0, &TpaMetrics::gumminess_n, true, "gumminess = hardness x cohesiveness (the paper's 'tackiness')"},
      {"chewiness", "mJ", 1e3, &TpaMetrics::chewiness_j, true, "chewiness = gumminess x springiness (the standard TPA chewiness)"},
      {"chewiness_ratio", "N", 1.0, &TpaMetrics::chewiness_ratio_n, true, "chewiness ratio = gumminess x D2 / D1"},
      {"resilience", "-", 1.0, &TpaMetrics::resilience, false, "resilience (upstroke / downstroke work of the first compression)"},
      {"work_first_compression", "mJ", 1e3, &TpaMetrics::work_first_compression_j, false, "first-compression work, downstroke only"},
  };
  return table;
}

const MetricInfo* FindMetric(std::string_view name) {
  struct Alias {
    std::string_view alias, canonical;
  };
  static constexpr Alias kAliases[] = {
      {"elasticity", "springiness"}, {"tackiness", "gumminess"}, {"paper_chewiness", "area1"}};
  for (const Alias& a : kAliases) {
    if (name == a.alias) {
      name = a.canonical;
      break;
    }
  }
  for (const MetricInfo& info : TpaMetricTable()) {
    if (info.name == name) return &info;
  }
  return nullptr;
}

}  // namespace pelletcal::core
