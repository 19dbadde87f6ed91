#include <algorithm>
#include <cmath>
#include <limits>

#include "pelletcal/calibration/campaign.h"

namespace pelletcal::calibration {

std::string_view RoundOutcomeName(RoundOutcome outcome) {
  switch (outcome) {
    case RoundOutcome::kVerified: return "verified";
    case RoundOutcome::kRefine: return "refine";
    case RoundOutcome::kRecentre: return "re-centre";
    case RoundOutcome::kUnreachable: return "unreachable";
    case RoundOutcome::kStop: return "stop";
  }
  return "unknown";
}

std::string_view VerdictName(Verdict verdict) {
  switch (verdict) {
    case Verdict::kInside: return "inside";
    case Verdict::kOutside: return "outside";
    case Verdict::kUndecided: return "undecided";
    case Verdict::kNotMeasured: return "not measured";
  }
  return "unknown";
}

Verdict JudgeInterval(double low_percent, double high_percent, double tolerance_percent) {
  if (!(low_percent <= high_percent)) return Verdict::kUndecided;  // NaN or empty
  if (low_percent >= -tolerance_percent && high_percent <= tolerance_percent) return Verdict::kInside;
  if (low_percent > tolerance_percent || high_percent < -tolerance_percent) return Verdict::kOutside;
  return Verdict::kUndecided;
}

std::string_view MoistureStatusName(MoistureStatus status) {
  switch (status) {
    case MoistureStatus::kVerified: return "verified";
    case MoistureStatus::kNotVerified: return "not verified";
    case MoistureStatus::kUndecided: return "undecided";
    case MoistureStatus::kUnreachable: return "unreachable";
  }
  return "unknown";
}

RoundDecision NextRound(const RoundState& state) {
  RoundDecision d;
  bool within = true, outside = false;
  for (const ResponseStats& r : state.matched) {
    const double delta = r.delta_percent;
    // Each response against its own band (ResponseStats::tolerance_percent), the round's when unset.
    const double tolerance = std::isfinite(r.tolerance_percent) ? r.tolerance_percent : state.tolerance_percent;
    constexpr double kInf = std::numeric_limits<double>::infinity();
    d.largest_delta_percent = std::isfinite(delta) ? std::max(d.largest_delta_percent, delta) : kInf;
    d.largest_band_fraction = std::isfinite(delta) ? std::max(d.largest_band_fraction, delta / tolerance) : kInf;
    const Verdict v = JudgeInterval(r.delta_low_percent, r.delta_high_percent, tolerance);
    within = within && v == Verdict::kInside;
    outside = outside || v == Verdict::kOutside;
  }
  d.undecided = !within && !outside;
  d.inside = within && !state.matched.empty();
  d.quasi_static_failed = state.quasi_static_failures > 0;
  d.pellets_failed = state.failed_pellets > 0;
  within = within && !d.quasi_static_failed && !d.pellets_failed;
  const bool unreachable = state.search_status == optimize::SearchStatus::kUnreachable;
  // The pellets decide, not the surfaces: a point whose every matched interval lies inside its
  // band passes even when the search read the targets outside what the design reached (the
  // surfaces' prediction there is off by their own error; a secant step cut at the region's
  // face reads so too). With confirm_on_fresh_seeds (the default) the confirmation on fresh
  // pellets then decides the pass alone.
  // Only a search that ran to an answer (matched, or the closest point) and at least one matched
  // response can pass.
  const bool searched = state.search_status == optimize::SearchStatus::kMatched || unreachable;
  if (within && searched && !state.matched.empty()) {
    d.outcome = RoundOutcome::kVerified;
    return d;
  }
  if (state.round >= state.max_rounds) {
    d.outcome = unreachable ? RoundOutcome::kUnreachable : RoundOutcome::kStop;
    return d;
  }
  // A missed verification means the surfaces are too coarse near the answer: zoom in on the
  // chosen point. An unreachable target means the region is in the wrong place: move it
  // there at the same size, so the next design reaches further in that direction.
  d.outcome = unreachable ? RoundOutcome::kRecentre : RoundOutcome::kRefine;
  d.next_levels = state.levels;
  for (std::size_t f = 0; f < d.next_levels.size(); ++f) {
    FactorLevels& l = d.next_levels[f];
    l.centre = state.chosen[f];
    if (!unreachable) l.step *= state.shrink;
    // Keep every design point inside the factor's range, alpha * |step| < 0.9 of the room on
    // either side. A centre near the range's edge shrinks the step to at most half what it
    // would be; closer still, the centre moves inwards instead, so a factor whose answer lies
    // on its edge (a friction of 0) does not collapse into a design of zero width.
    const double minimum = f < state.minimum.size() ? state.minimum[f] : 0.0;
    const double maximum = f < state.maximum.size() ? state.maximum[f] : std::numeric_limits<double>::infinity();
    const double wanted = std::abs(l.step);
    const double room = std::min(l.centre - minimum, maximum - l.centre);
    const double limit = 0.9 * room / state.alpha;
    if (wanted > limit) {
      double step = std::max(limit, 0.5 * wanted);
      if (std::isfinite(maximum)) step = std::min(step, 0.9 * (maximum - minimum) / (2.0 * state.alpha));
      const double reach = state.alpha * step / 0.9;
      l.centre = std::clamp(l.centre, minimum + reach, std::max(minimum + reach, maximum - reach));
      l.step = std::copysign(step, l.step);
    }
  }
  return d;
}

}  // namespace pelletcal::calibration
