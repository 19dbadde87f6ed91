#include "pelletcal/calibration/plan.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>
#include <stdexcept>

namespace pelletcal::calibration {

std::string_view LoadingName(core::Loading loading) { return loading == core::Loading::kRadial ? "radial" : "axial"; }

bool LoadingFromName(std::string_view name, core::Loading* loading) {
  for (core::Loading l : {core::Loading::kAxial, core::Loading::kRadial})
    if (name == LoadingName(l)) {
      *loading = l;
      return true;
    }
  return false;
}

std::string ResponseMapping::MeasuredColumn() const {
  return joint ? column.substr(LoadingName(loading).size() + 1) : column;
}

std::string ResponseMapping::MetricKey() const {
  const std::string name(metric != nullptr ? metric->name : "");
  return joint ? std::string(LoadingName(loading)) + "_" + name : name;
}

CampaignPlan WithJointLoadings(CampaignPlan plan, const std::vector<core::Loading>& loadings) {
  if (loadings.size() < 2) throw PlanError(plan.source + ": a joint calibration needs two loading directions");
  for (std::size_t i = 0; i < loadings.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (loadings[i] == loadings[j])
        throw PlanError(plan.source + ": loading " + std::string(LoadingName(loadings[i])) + " is given twice");
  std::vector<ResponseMapping> joint;
  for (core::Loading loading : loadings)
    for (ResponseMapping r : plan.responses) {
      if (r.joint) throw PlanError(plan.source + ": the plan is calibrated jointly already");
      r.joint = true;
      r.loading = loading;
      r.column = std::string(LoadingName(loading)) + "_" + r.column;
      joint.push_back(std::move(r));
    }
  plan.responses = std::move(joint);
  plan.loadings = loadings;
  return plan;
}

DesignLevels CampaignPlan::LevelsFor(int moisture_pct) const {
  const auto it = levels_by_moisture.find(moisture_pct);
  return it == levels_by_moisture.end() ? default_levels : it->second;
}

const core::SimulationConfig& CampaignPlan::SimulationFor(int moisture_pct) const {
  const auto it = simulation_by_moisture.find(moisture_pct);
  return it == simulation_by_moisture.end() ? simulation : it->second;
}

int CampaignPlan::PelletCap() const { return std::max(replicates, max_replicates); }

int CampaignPlan::SequentialLooks() const {
  const int batch = std::max(1, replicates);
  return (std::max(batch, PelletCap()) + batch - 1) / batch;
}

double CampaignPlan::LookConfidence(bool confirmation) const {
  if (verification == VerificationRule::kSpend)
    return 1.0 - (1.0 - confidence) / (static_cast<double>(std::max(1, max_rounds)) * SequentialLooks());
  if (!confirmation || !correct_confirmation_looks) return confidence;
  return 1.0 - (1.0 - confidence) / SequentialLooks();
}

double CampaignPlan::VerdictConfidence() const {
  if (verification == VerificationRule::kSpend) return LookConfidence(false);
  return confirm_on_fresh_seeds ? LookConfidence(true) : confidence;
}

bool CampaignPlan::IsValid(std::string* error) const {
  auto fail = [&](const std::string& field, double value, const std::string& rule) {
    if (error) {
      std::ostringstream s;
      s.precision(10);
      s << field << " = " << value << " " << rule;
      *error = s.str();
    }
    return false;
  };
  std::string message;
  if (factors.size() < 3 || factors.size() > 6)
    return fail("factors", static_cast<double>(factors.size()), "must be 3..6 (the three bond factors and up to three more)");
  {
    // Exactly the set MakeFactorSet builds: the bond factors, then each extra once, in catalogue order.
    std::vector<std::string> extras;
    std::string given;
    for (const CalibrationFactor* f : factors) {
      given += (given.empty() ? "" : ", ") + (f != nullptr ? std::string(f->key) : std::string("(none)"));
      if (f != nullptr && !f->required()) extras.emplace_back(f->key);
    }
    bool same = false;
    try {
      same = MakeFactorSet(extras) == factors;
    } catch (const std::invalid_argument&) {
    }
    if (!same) {
      if (error) *error = "factors = [" + given + "] must be the three bond factors, then each further factor once in catalogue order";
      return false;
    }
  }
  if (design.num_factors != static_cast<int>(factors.size()))
    return fail("design.num_factors", design.num_factors, "must be " + std::to_string(factors.size()) + " (one per factor)");
  // A yield-ratio factor would be silently ignored where a yield stress is given (it wins).
  for (const CalibrationFactor* f : factors)
    if (f->key == "bond_yield_ratio") {
      if (simulation.bond.yield_stress_pa > 0.0)
        return fail("simulation.bond.yield_stress_pa", simulation.bond.yield_stress_pa,
                    "must be 0 with the factor bond_yield_ratio (a yield stress overrides the ratio)");
      for (const auto& [moisture, sim] : simulation_by_moisture)
        if (sim.bond.yield_stress_pa > 0.0)
          return fail("moisture." + std::to_string(moisture) + ".simulation.bond.yield_stress_pa", sim.bond.yield_stress_pa,
                      "must be 0 with the factor bond_yield_ratio (a yield stress overrides the ratio)");
    }
  // The base run at the design centre when the levels give one (DesignCentre).
  core::SimulationConfig centre_run = simulation;
  bool centre_physical = true;
  if (default_levels.size() == factors.size()) {
    const std::optional<FactorValues> centre = DesignCentre(factors, default_levels);
    centre_physical = centre.has_value();
    if (centre) centre_run = WithFactors(factors, simulation, *centre);
  }
  if (centre_physical && !centre_run.IsValid(&message)) {
    if (error) *error = "simulation." + message;
    return false;
  }
  if (!design.IsValid(&message)) {
    if (error) *error = message;
    return false;
  }
  if (loadings.size() == 1) return fail("loadings", 1, "must be empty (one direction) or two directions");
  for (std::size_t i = 0; i < loadings.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (loadings[i] == loadings[j]) {
        if (error) *error = "loadings names " + std::string(LoadingName(loadings[i])) + " twice";
        return false;
      }
  for (const ResponseMapping& r : responses)
    if (r.joint && std::find(loadings.begin(), loadings.end(), r.loading) == loadings.end()) {
      if (error) *error = "responses." + r.column + " is of loading " + std::string(LoadingName(r.loading)) + ", which the plan does not run";
      return false;
    }
  for (const ResponseMapping& r : responses)
    if (r.joint != (loadings.size() > 1)) {
      if (error) *error = "responses." + r.column + (r.joint ? " is of a joint calibration, the plan is not" : " is not of the joint calibration (WithJointLoadings)");
      return false;
    }
  int matched = 0;
  for (const ResponseMapping& r : responses) {
    if (r.metric == nullptr) {
      if (error) *error = "responses." + r.column + " has no metric";
      return false;
    }
    if (!(r.weight >= 0.0) || !std::isfinite(r.weight)) return fail("responses." + r.column + ".weight", r.weight, "must be >= 0");
    matched += r.matched();
  }
  if (matched == 0) {
    if (error) *error = "no response has weight > 0, so nothing would be calibrated";
    return false;
  }
  if (replicates < 1) return fail("replicates", replicates, "must be >= 1");
  if (max_replicates < 0) return fail("max_replicates", max_replicates, "must be >= 0");
  if (!(confidence > 0.0 && confidence < 1.0)) return fail("confidence", confidence, "must be in (0, 1)");
  if (!(futility_power >= 0.0 && futility_power < 1.0)) return fail("futility_power", futility_power, "must be in [0, 1)");
  if (!(tolerance_percent > 0.0) || !std::isfinite(tolerance_percent)) return fail("tolerance_percent", tolerance_percent, "must be > 0");
  if (max_rounds < 1) return fail("max_rounds", max_rounds, "must be >= 1");
  if (quasi_static_reruns < 0 || quasi_static_reruns > 4)
    return fail("quasi_static_reruns", quasi_static_reruns, "must be in 0..4");
  if (common_packings < 0 || common_packings > 50) return fail("common_packings", common_packings, "must be in 0..50");
  if (level_pellets < 0 || level_pellets > 500) return fail("level_pellets", level_pellets, "must be in 0..500");
  if (level_pellets > 0 && common_packings == 0)
    return fail("level_pellets", level_pellets,
                "needs common_packings >= 1 (without common packings every design run has its own packing and the centre runs set the level)");
  if (!(shrink > 0.0 && shrink <= 1.0)) return fail("shrink", shrink, "must be in (0, 1]");
  auto check_levels = [&](const DesignLevels& levels, const std::string& where) {
    if (levels.size() != factors.size())
      return fail(where + "*", static_cast<double>(levels.size()), "levels given; need one per factor (" + std::to_string(factors.size()) + ")");
    for (std::size_t f = 0; f < levels.size(); ++f) {
      const std::string name = where + std::string(factors[f]->key);
      if (!std::isfinite(levels[f].centre)) return fail(name + ".centre", levels[f].centre, "must be finite");
      if (!std::isfinite(levels[f].step) || levels[f].step == 0.0) return fail(name + ".step", levels[f].step, "must be finite and non-zero");
    }
    return true;
  };
  if (!check_levels(default_levels, "factors.")) return false;
  for (const auto& [moisture, levels] : levels_by_moisture)
    if (!check_levels(levels, "moisture." + std::to_string(moisture) + ".factors.")) return false;
  return true;
}

}  // namespace pelletcal::calibration
