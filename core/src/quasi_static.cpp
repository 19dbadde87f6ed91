// Quasi-static evidence of a TPA run and its check (docs/model.md §3.4, docs/dem.md): the
// segment and sample rules are documented at QuasiStaticSegment in simulate.h.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <iterator>
#include <limits>
#include <numbers>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "pelletcal/base/format.h"
#include "pelletcal/core/simulate.h"

namespace pelletcal::core {
namespace {

// Samples [begin, end) of one stroke's part. `reference_force` normalises the imbalance (the
// stroke's peak F_fixed); the kinetic-energy ratio is taken from index `kinetic_from` on, with
// the work counted from `work_at_stroke_start`.
QuasiStaticSegment EvaluateSegment(const std::vector<CurveSample>& curve, std::size_t begin, std::size_t end,
                                   double reference_force, std::size_t kinetic_from, double work_at_stroke_start,
                                   const QuasiStaticInputs& in) {
  QuasiStaticSegment s;
  if (!(reference_force > 0.0)) return s;
  int count = 0, kinetic_count = 0;
  double peak = -std::numeric_limits<double>::infinity();
  double imbalance = 0.0, kinetic_max = 0.0, kinetic_sum = 0.0;
  for (std::size_t k = begin; k < end; ++k) {
    const CurveSample& c = curve[k];
    // No compressive load on either plate: no particle pressed on one (with liquid bridges,
    // docs/model.md §1.8, a plate may pull on grains; that is not the load being judged).
    if (!(std::max(c.force_moving_n, c.force_fixed_n) > 0.0)) continue;
    ++count;
    peak = std::max(peak, c.force_fixed_n);
    imbalance = std::max(imbalance, std::abs(c.force_moving_n - c.force_fixed_n) / reference_force);
    if (k < kinetic_from) continue;
    // The specimen's kinetic energy, without debris (CurveSample::specimen_kinetic_energy_j):
    // a loose grain rolling on a plate at constant speed does not load it. Kinetic energy
    // without work done by the stroke is infinitely far from quasi-static.
    const double work = c.compressive_work_j - work_at_stroke_start;
    const double kinetic = c.specimen_kinetic_energy_j;
    const double ratio = work > 0.0      ? kinetic / work
                         : kinetic > 0.0 ? std::numeric_limits<double>::infinity()
                                         : 0.0;
    kinetic_max = std::max(kinetic_max, ratio);
    kinetic_sum += ratio;
    ++kinetic_count;
  }
  // A part in which only the moving plate touches (F_fixed <= 0 throughout) has no measured
  // force and no confining pressure for the inertial number: it carries no load.
  if (count == 0 || !(peak > 0.0)) return s;
  s.samples = count;
  s.peak_force_n = peak;
  s.reference_force_n = reference_force;
  s.force_imbalance_max = imbalance;
  if (kinetic_count > 0) {
    s.kinetic_to_work_max = kinetic_max;
    s.kinetic_to_work_mean = kinetic_sum / kinetic_count;
  }
  const double pressure = peak / in.loaded_area_m2;
  s.inertial_number =
      in.plate_speed_m_s / in.specimen_height_m * in.grain_diameter_m * std::sqrt(in.density_kg_m3 / pressure);
  return s;
}

// First index in [begin, end) with the largest F_fixed (end if the range is empty).
std::size_t PeakIndex(const std::vector<CurveSample>& curve, std::size_t begin, std::size_t end) {
  std::size_t peak = end;
  for (std::size_t k = begin; k < end; ++k) {
    if (peak == end || curve[k].force_fixed_n > curve[peak].force_fixed_n) peak = k;
  }
  return peak;
}

// First index in [begin, end) with F_fixed >= threshold (end if none).
std::size_t FirstAtLeast(const std::vector<CurveSample>& curve, std::size_t begin, std::size_t end,
                         double threshold) {
  for (std::size_t k = begin; k < end; ++k) {
    if (curve[k].force_fixed_n >= threshold) return k;
  }
  return end;
}

double MaxOrNan(double a, double b) {
  if (std::isnan(a)) return b;
  if (std::isnan(b)) return a;
  return std::max(a, b);
}

std::string Number(double v) { return base::SignificantNumber(v, 3); }

}  // namespace

const std::vector<QuasiStaticSegmentInfo>& QuasiStaticSegmentTable() {
  static const std::vector<QuasiStaticSegmentInfo> table = {
      {"before_peak", "first compression before the peak", &QuasiStaticEvidence::before_peak},
      {"after_peak", "first compression after the peak", &QuasiStaticEvidence::after_peak},
      {"second_compression", "second compression", &QuasiStaticEvidence::second_compression},
  };
  return table;
}

QuasiStaticInputs QuasiStaticInputsOf(const SimulationConfig& config, double specimen_height_m,
                                      double mean_particle_radius_m) {
  QuasiStaticInputs in;
  in.plate_speed_m_s = config.tpa.plate_speed_m_s;
  in.specimen_height_m = specimen_height_m;
  in.stroke_time_s = config.tpa.strain * specimen_height_m / config.tpa.plate_speed_m_s;
  in.wait_s = config.tpa.wait_s;
  in.trigger_force_n = config.tpa.trigger_force_n;
  in.grain_diameter_m = 2.0 * mean_particle_radius_m;
  in.density_kg_m3 = config.particle.density_kg_m3 * config.numerics.mass_scaling;
  const PelletOptions& o = config.pellet;
  in.loaded_area_m2 = o.loading == Loading::kAxial ? 0.25 * std::numbers::pi * o.diameter_m * o.diameter_m
                                                   : o.diameter_m * o.height_m;
  return in;
}

namespace {

// The regular samples, each with its forces averaged over the time since the previous regular
// sample (the extra second-bite samples between them are sub-interval means): the evidence is
// the same at any density of extra samples, and a curve of regular samples only is itself.
std::vector<CurveSample> RegularSamples(const std::vector<CurveSample>& curve) {
  std::vector<CurveSample> regular;
  regular.reserve(curve.size());
  std::size_t previous = 0;  // index of the last regular sample kept
  for (std::size_t k = 0; k < curve.size(); ++k) {
    if (!curve[k].regular) continue;
    CurveSample s = curve[k];
    if (!regular.empty() && k > previous + 1) {
      double moving = 0.0, fixed = 0.0;
      for (std::size_t j = previous + 1; j <= k; ++j) {
        const double duration = curve[j].time_s - curve[j - 1].time_s;
        moving += curve[j].force_moving_n * duration;
        fixed += curve[j].force_fixed_n * duration;
      }
      const double span = curve[k].time_s - curve[previous].time_s;
      s.force_moving_n = moving / span;
      s.force_fixed_n = fixed / span;
    }
    regular.push_back(s);
    previous = k;
  }
  return regular;
}

}  // namespace

QuasiStaticEvidence EvaluateQuasiStatic(const std::vector<CurveSample>& all_samples, const QuasiStaticInputs& in) {
  const std::vector<CurveSample> curve = RegularSamples(all_samples);
  QuasiStaticEvidence e;
  const std::size_t n = curve.size();
  const double stroke = in.stroke_time_s;
  const double down2_start = 2.0 * stroke + in.wait_s, down2_end = 3.0 * stroke + in.wait_s;
  std::size_t end1 = 0;  // first downstroke: [0, end1)
  while (end1 < n && curve[end1].profile_time_s <= stroke) ++end1;
  std::size_t begin2 = end1;  // second downstroke: [begin2, end2)
  while (begin2 < n && curve[begin2].profile_time_s <= down2_start) ++begin2;
  std::size_t end2 = begin2;
  while (end2 < n && curve[end2].profile_time_s <= down2_end) ++end2;

  // First compression from its trigger sample (as AnalyzeTpa), split at the hardness peak;
  // the kinetic ratio from half the peak on.
  const std::size_t trigger1 = FirstAtLeast(curve, 0, end1, in.trigger_force_n);
  const std::size_t peak1 = PeakIndex(curve, trigger1, end1);
  if (peak1 < end1 && curve[peak1].force_fixed_n > 0.0) {
    const double f1 = curve[peak1].force_fixed_n;
    const std::size_t half1 = FirstAtLeast(curve, trigger1, end1, 0.5 * f1);
    e.before_peak = EvaluateSegment(curve, trigger1, peak1 + 1, f1, half1, 0.0, in);
    e.after_peak = EvaluateSegment(curve, peak1 + 1, end1, f1, peak1 + 1, 0.0, in);
  }
  // Second compression from its trigger sample: its own peak and half-peak; work counted from
  // the start of the stroke (the last sample before it: the plate is at rest there, or
  // leaving the pellet). No trigger: the plate never met the pellet again, no segment.
  const std::size_t trigger2 = FirstAtLeast(curve, begin2, end2, in.trigger_force_n);
  const std::size_t peak2 = PeakIndex(curve, trigger2, end2);
  if (peak2 < end2 && curve[peak2].force_fixed_n > 0.0) {
    const double f2 = curve[peak2].force_fixed_n;
    const std::size_t half2 = FirstAtLeast(curve, trigger2, end2, 0.5 * f2);
    const double work0 = begin2 > 0 ? curve[begin2 - 1].compressive_work_j : 0.0;
    e.second_compression = EvaluateSegment(curve, trigger2, end2, f2, half2, work0, in);
  }

  for (const QuasiStaticSegmentInfo& info : QuasiStaticSegmentTable()) {
    const QuasiStaticSegment& s = e.*info.field;
    if (s.samples == 0) continue;
    e.kinetic_to_work_max = MaxOrNan(e.kinetic_to_work_max, s.kinetic_to_work_max);
    e.force_imbalance_max = MaxOrNan(e.force_imbalance_max, s.force_imbalance_max);
    e.inertial_number_max = MaxOrNan(e.inertial_number_max, s.inertial_number);
  }
  return e;
}

std::string_view KineticStatisticName(KineticStatistic statistic) {
  return statistic == KineticStatistic::kMean ? "mean" : "max";
}

bool QuasiStaticCriteria::IsValid(std::string* error) const {
  const std::pair<const char*, double> limits[] = {{"quasi_static.max_inertial_number", max_inertial_number},
                                                   {"quasi_static.max_force_imbalance", max_force_imbalance},
                                                   {"quasi_static.max_kinetic_to_work", max_kinetic_to_work}};
  for (const auto& [key, value] : limits) {
    if (!(value > 0.0) || !std::isfinite(value)) {
      if (error) *error = std::string(key) + " = " + Number(value) + ": must be a finite number > 0";
      return false;
    }
  }
  return true;
}

QuasiStaticVerdict CheckQuasiStatic(const QuasiStaticEvidence& evidence, const QuasiStaticCriteria& criteria) {
  QuasiStaticVerdict verdict;
  if (evidence.before_peak.samples == 0) {
    verdict.reason = "no quasi-static evidence: the first compression never reaches the trigger force";
    return verdict;
  }
  struct Quantity {
    std::string name;
    double QuasiStaticSegment::*field;
    double limit;
    double largest;
  };
  const bool mean_kinetic = criteria.kinetic_statistic == KineticStatistic::kMean;
  Quantity quantities[] = {
      {"inertial number", &QuasiStaticSegment::inertial_number, criteria.max_inertial_number, 0.0},
      {"force imbalance", &QuasiStaticSegment::force_imbalance_max, criteria.max_force_imbalance, 0.0},
      {mean_kinetic ? "mean kinetic energy / work" : "kinetic energy / work",
       mean_kinetic ? &QuasiStaticSegment::kinetic_to_work_mean : &QuasiStaticSegment::kinetic_to_work_max,
       criteria.max_kinetic_to_work, 0.0},
  };
  for (const QuasiStaticSegmentInfo& info : QuasiStaticSegmentTable()) {
    const QuasiStaticSegment& s = evidence.*info.field;
    if (s.samples == 0) continue;
    if (info.field == &QuasiStaticEvidence::second_compression && !criteria.judge_second_compression) continue;
    for (Quantity& q : quantities) {
      const double v = s.*q.field;
      if (!(v <= q.limit)) {  // NaN fails
        verdict.reason = q.name + " " + Number(v) + (std::isnan(v) ? " (not finite)" : " > ") +
                         (std::isnan(v) ? std::string() : Number(q.limit)) + " in the " +
                         std::string(info.description);
        return verdict;
      }
      q.largest = std::max(q.largest, v);
    }
  }
  verdict.pass = true;
  verdict.reason = "quasi-static in every judged segment: largest";
  for (std::size_t k = 0; k < std::size(quantities); ++k) {
    const Quantity& q = quantities[k];
    verdict.reason += std::string(k ? ", " : " ") + q.name + " " + Number(q.largest) + " <= " + Number(q.limit);
  }
  if (!criteria.judge_second_compression && evidence.second_compression.samples > 0)
    verdict.reason += " (second compression not judged)";
  return verdict;
}

}  // namespace pelletcal::core
