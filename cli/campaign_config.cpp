#include "campaign_config.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>
#include <sstream>

#include <toml++/toml.h>

#include "common.h"

namespace pelletcal::cli {
namespace {

using calibration::DesignLevels;

std::string FactorList() {
  std::string list;
  for (const auto& f : calibration::FactorCatalogue()) list += (list.empty() ? "" : ", ") + std::string(f.key);
  return list;
}

// "_pa, _kpa, ..." : the unit suffixes a factor's centre and step accept, SI first.
std::string SuffixList(base::Dimension dimension) {
  std::string list;
  for (const base::Unit& u : base::UnitsOf(dimension))
    list += (list.empty() ? "" : "/") + (u.key.empty() ? std::string() : "_" + std::string(u.key));
  return list;
}

// "_pa", "_n_m3" or "" (dimensionless): the SI suffix of the dimension's keys.
std::string SiSuffix(base::Dimension dimension) {
  const std::string_view key = base::UnitsOf(dimension).front().key;
  return key.empty() ? "" : "_" + std::string(key);
}

// Matches "centre_kpa" against `stem` ("centre") and the dimension's suffixes.
bool MatchUnitKey(const std::string& key, const std::string& stem, base::Dimension dimension, double* to_si) {
  for (const base::Unit& u : base::UnitsOf(dimension)) {
    const std::string full = u.key.empty() ? stem : stem + "_" + std::string(u.key);
    if (key == full) {
      *to_si = u.to_si;
      return true;
    }
  }
  return false;
}

std::string Where(const std::string& source, const toml::node& node) {
  const auto& s = node.source();
  return s.begin.line > 0 ? source + ":" + std::to_string(s.begin.line) : source;
}

double Real(const toml::node& node, const std::string& key, const std::string& source) {
  if (const auto v = node.value<double>()) {
    if (!std::isfinite(*v)) throw UserError(Where(source, node) + ": " + key + " = " + FormatNumber(*v) + " is not finite");
    return *v;
  }
  throw UserError(Where(source, node) + ": " + key + " must be a number");
}

std::int64_t Integer(const toml::node& node, const std::string& key, const std::string& source) {
  if (const auto v = node.value_exact<std::int64_t>()) return *v;
  throw UserError(Where(source, node) + ": " + key + " must be an integer");
}

bool Bool(const toml::node& node, const std::string& key, const std::string& source) {
  if (const auto v = node.value_exact<bool>()) return *v;
  throw UserError(Where(source, node) + ": " + key + " must be true or false");
}

std::string String(const toml::node& node, const std::string& key, const std::string& source) {
  if (const auto v = node.value_exact<std::string>()) return *v;
  throw UserError(Where(source, node) + ": " + key + " must be a string");
}

const toml::table& AsTable(const toml::node& node, const std::string& key, const std::string& source) {
  if (const auto* t = node.as_table()) return *t;
  throw UserError(Where(source, node) + ": [" + key + "] must be a table");
}

// The campaign's factors: the three bond factors and every sub-model factor [factors] names.
calibration::FactorSet ReadFactorSet(const toml::table& table, const std::string& source) {
  std::vector<std::string> extra;
  for (const auto& [key, node] : table) {
    const std::string name(key.str());
    const calibration::CalibrationFactor* factor = calibration::FindFactor(name);
    if (factor == nullptr)
      throw UserError(Where(source, node) + ": unknown factor 'factors." + name + "' (factors: " + FactorList() + ")");
    if (!factor->required()) extra.push_back(name);
  }
  if (extra.size() > 3) {
    std::string names;
    for (const std::string& e : extra) names += (names.empty() ? "" : ", ") + e;
    throw UserError(source + ": [factors] names " + std::to_string(extra.size()) + " further factors (" + names +
                    "); a design takes at most 3 besides the bond factors (k <= 6)");
  }
  return calibration::MakeFactorSet(extra);
}

// [factors] or [moisture.N.factors]: bond_stiffness = {centre_n_m3, step_n_m3}, ... in any
// unit of the factor's dimension (critical_stress: centre_pa, centre_kpa, centre_mpa, ...).
// `levels` has one entry per factor of `set`; [moisture.N.factors] may only re-level them.
void ReadFactorLevels(const toml::table& table, const std::string& prefix, const std::string& source,
                      const calibration::FactorSet& set, DesignLevels& levels, bool require_all) {
  std::set<std::string> seen;
  for (const auto& [key, node] : table) {
    const std::string name(key.str());
    int index = -1;
    for (std::size_t f = 0; f < set.size(); ++f)
      if (name == set[f]->key) index = static_cast<int>(f);
    if (index < 0) {
      if (calibration::FindFactor(name) != nullptr)
        throw UserError(Where(source, node) + ": '" + prefix + name + "' is not a factor of this campaign; add [factors." +
                        name + "] to vary it at every moisture content");
      throw UserError(Where(source, node) + ": unknown factor '" + prefix + name + "' (factors: " + FactorList() + ")");
    }
    seen.insert(name);
    const base::Dimension dimension = set[static_cast<std::size_t>(index)]->dimension;
    const std::string suffixes = SuffixList(dimension);
    bool have_centre = false, have_step = false;
    for (const auto& [field, value] : AsTable(node, prefix + name, source)) {
      const std::string f(field.str());
      const std::string full = prefix + name + "." + f;
      double to_si = 1.0;
      const bool is_centre = MatchUnitKey(f, "centre", dimension, &to_si);
      const bool is_step = !is_centre && MatchUnitKey(f, "step", dimension, &to_si);
      if (!is_centre && !is_step)
        throw UserError(Where(source, value) + ": unknown key '" + full + "' (expected centre and step, unit " +
                        (suffixes.empty() ? "none" : suffixes) + ")");
      if ((is_centre && have_centre) || (is_step && have_step))
        throw UserError(Where(source, value) + ": " + full + " gives the " + (is_centre ? "centre" : "step") +
                        " of " + prefix + name + " a second time; keep one");
      const double v = Real(value, full, source) * to_si;
      if (is_centre) levels[static_cast<std::size_t>(index)].centre = v, have_centre = true;
      else levels[static_cast<std::size_t>(index)].step = v, have_step = true;
      if (is_step && v == 0.0) throw UserError(Where(source, value) + ": " + full + " = 0 must be non-zero");
    }
    const std::string suffix = SiSuffix(dimension);
    if (!have_centre || !have_step)
      throw UserError(source + ": " + prefix + name + " needs both centre" + suffix + " and step" + suffix);
  }
  if (require_all)
    for (const calibration::CalibrationFactor* f : set)
      if (!seen.count(std::string(f->key))) {
        const std::string suffix = SiSuffix(f->dimension);
        throw UserError(source + ": [factors." + std::string(f->key) + "] is missing (centre" + suffix + ", step" +
                        suffix + ")");
      }
}

// The design sets the bond factors for every run: [calibration] or a bond key they set, given in
// a [simulation] table, would be silently lost.
void RefuseBondFactorKeys(const toml::table& simulation, const std::string& where, const std::string& instead,
                          const std::string& source) {
  if (const toml::node* calibration = simulation.get("calibration"))
    throw UserError(Where(source, *calibration) + ": " + where + " may not have a [calibration] table (the bond factors are the design's; use " +
                    instead + ")");
  if (const toml::table* bond = simulation["bond"].as_table())
    for (const auto& [bond_key, bond_node] : *bond)
      for (const char* stem : {"normal_stiffness", "shear_stiffness", "critical_normal_stress", "critical_shear_stress",
                               "disc_scale"})
        if (std::string(bond_key.str()).rfind(stem, 0) == 0)
          throw UserError(Where(source, bond_node) + ": " + where + ".bond." + std::string(bond_key.str()) +
                          " is set by the design's factors; use " + instead + " instead");
}

// A sub-model factor's `simulate` key given a value in a [simulation] table would be silently
// replaced by the design: refuse it ("particle.friction_sliding", also with a unit suffix).
void RefuseFactorKeys(const toml::table& simulation, const std::string& where, const calibration::FactorSet& set,
                      const std::string& source) {
  for (const calibration::CalibrationFactor* f : set) {
    if (f->simulation_key.empty()) continue;
    const std::string key(f->simulation_key);
    const std::string section = key.substr(0, key.find('.'));
    const std::string stem = key.substr(key.find('.') + 1);
    const toml::table* table = simulation[section].as_table();
    if (table == nullptr) continue;
    for (const auto& [given, node] : *table) {
      double to_si = 1.0;
      if (MatchUnitKey(std::string(given.str()), stem, f->dimension, &to_si))
        throw UserError(Where(source, node) + ": " + where + "." + section + "." + std::string(given.str()) +
                        " is the design factor " + std::string(f->key) + " of this campaign; remove it (the design sets it, [factors." +
                        std::string(f->key) + "])");
    }
  }
}

// A campaign's [simulation] table is checked at the design centre (calibration::DesignCentre);
// RunCampaign checks every design point again before any run.
void RequireValidAtCentre(const core::SimulationConfig& simulation, const calibration::FactorSet& set,
                          const calibration::DesignLevels& levels, const std::string& source) {
  const std::optional<calibration::FactorValues> centre = calibration::DesignCentre(set, levels);
  if (!centre) return;  // the factor checks name the centre outside its range
  std::string error;
  if (!calibration::WithFactors(set, simulation, *centre).IsValid(&error))
    throw UserError(source + ": invalid configuration" + (set.size() > 3 ? " at the design centre" : std::string()) +
                    ": " + error);
}

}  // namespace

void SetLoadings(CampaignConfig& config, const std::vector<core::Loading>& loadings) {
  if (loadings.empty()) throw UserError("no loading direction given");
  const core::Loading loading = loadings.front();
  config.plan.simulation.pellet.loading = loading;
  config.simulation.simulation.pellet.loading = loading;
  for (auto& [moisture, simulation] : config.plan.simulation_by_moisture) simulation.pellet.loading = loading;
  config.plan.responses = config.responses;
  config.plan.loadings.clear();
  if (loadings.size() > 1) {
    try {
      config.plan = calibration::WithJointLoadings(config.plan, loadings);
    } catch (const calibration::PlanError& e) {
      throw UserError(e.what());
    }
  }
}

std::vector<core::Loading> ParseLoadings(const std::string& text, const std::string& what) {
  std::vector<core::Loading> loadings;
  std::string rest = text;
  for (std::size_t start = 0;;) {  // comma-separated, surrounding spaces allowed, no empty item
    const std::size_t comma = rest.find(',', start);
    std::string one = rest.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    one.erase(0, one.find_first_not_of(' '));
    one.erase(one.find_last_not_of(' ') + 1);
    core::Loading l = core::Loading::kAxial;
    if (!calibration::LoadingFromName(one, &l))
      throw UserError(what + " = '" + text + "' must be axial, radial or axial,radial");
    if (std::find(loadings.begin(), loadings.end(), l) != loadings.end())
      throw UserError(what + " = '" + text + "' names " + one + " twice");
    loadings.push_back(l);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (loadings.empty()) throw UserError(what + " = '" + text + "' must be axial, radial or axial,radial");
  return loadings;
}

CampaignConfig LoadCampaignConfig(const std::string& path) {
  if (!std::filesystem::exists(path)) throw UserError(path + ": no such file");
  toml::table root;
  try {
    root = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    std::string what(e.description());
    throw UserError(path + ":" + std::to_string(e.source().begin.line) + ": " + what);
  }
  CampaignConfig c;
  calibration::CampaignPlan& plan = c.plan;
  plan.source = path;
  std::vector<core::Loading> loadings{core::Loading::kAxial};
  static const std::set<std::string> kSections{"campaign", "simulation", "factors", "moisture", "responses"};
  for (const auto& [key, node] : root) {
    if (!kSections.count(std::string(key.str())))
      throw UserError(Where(path, node) + ": unknown section '" + std::string(key.str()) +
                      "' (sections: campaign, simulation, factors, moisture, responses)");
  }

  if (const auto* campaign = root["campaign"].as_table()) {
    // A confirmation setting means nothing when each round's own pellets decide.
    std::string confirmation_key;
    const toml::node* verification_node = nullptr;
    for (const auto& [key, node] : *campaign) {
      const std::string k(key.str());
      const std::string full = "campaign." + k;
      if (k == "loading") {
        // "axial", "radial", "axial,radial" or ["axial", "radial"] (both: calibrated jointly).
        std::string v;
        if (const toml::array* list = node.as_array()) {
          for (const toml::node& item : *list) {
            const std::string one = String(item, full, path);
            if (one.find(',') != std::string::npos)
              throw UserError(Where(path, item) + ": " + full + " item '" + one + "' must be axial or radial");
            v += (v.empty() ? "" : ",") + one;
          }
        } else {
          v = String(node, full, path);
        }
        loadings = ParseLoadings(v, Where(path, node) + ": " + full);
      } else if (k == "replicates") {
        const auto v = Integer(node, full, path);
        if (v < 1 || v > 100) throw UserError(Where(path, node) + ": " + full + " = " + std::to_string(v) + " must be in 1..100");
        plan.replicates = static_cast<int>(v);
      } else if (k == "max_replicates") {
        const auto v = Integer(node, full, path);
        if (v < 0 || v > 1000) throw UserError(Where(path, node) + ": " + full + " = " + std::to_string(v) + " must be in 0..1000 (0: replicates only)");
        plan.max_replicates = static_cast<int>(v);
      } else if (k == "confidence") {
        plan.confidence = Real(node, full, path);
        if (!(plan.confidence > 0 && plan.confidence < 1)) throw UserError(Where(path, node) + ": " + full + " = " + FormatNumber(plan.confidence) + " must be in (0, 1)");
      } else if (k == "require_quasi_static") {
        plan.require_quasi_static = Bool(node, full, path);
      } else if (k == "quasi_static_reruns") {
        const auto v = Integer(node, full, path);
        if (v < 0 || v > 4) throw UserError(Where(path, node) + ": " + full + " = " + std::to_string(v) + " must be in 0..4");
        plan.quasi_static_reruns = static_cast<int>(v);
      } else if (k == "confirm_on_fresh_seeds") {
        plan.confirm_on_fresh_seeds = Bool(node, full, path);
        confirmation_key = full;
      } else if (k == "correct_confirmation_looks") {
        plan.correct_confirmation_looks = Bool(node, full, path);
        confirmation_key = full;
      } else if (k == "verification") {
        const std::string rule = String(node, full, path);
        if (rule != "confirm" && rule != "spend")
          throw UserError(Where(path, node) + ": " + full + " = '" + rule + "' must be confirm or spend");
        plan.verification = rule == "spend" ? calibration::VerificationRule::kSpend : calibration::VerificationRule::kConfirm;
        verification_node = &node;
      } else if (k == "futility_stop") {
        plan.futility_stop = Bool(node, full, path);
      } else if (k == "futility_power") {
        plan.futility_power = Real(node, full, path);
        if (!(plan.futility_power >= 0 && plan.futility_power < 1))
          throw UserError(Where(path, node) + ": " + full + " = " + FormatNumber(plan.futility_power) + " must be in [0, 1)");
      } else if (k == "tolerance_percent") {
        plan.tolerance_percent = Real(node, full, path);
        if (!(plan.tolerance_percent > 0)) throw UserError(Where(path, node) + ": " + full + " = " + FormatNumber(plan.tolerance_percent) + " must be > 0");
      } else if (k == "max_rounds") {
        const auto v = Integer(node, full, path);
        if (v < 1 || v > 20) throw UserError(Where(path, node) + ": " + full + " = " + std::to_string(v) + " must be in 1..20");
        plan.max_rounds = static_cast<int>(v);
      } else if (k == "shrink") {
        plan.shrink = Real(node, full, path);
        if (!(plan.shrink > 0 && plan.shrink <= 1)) throw UserError(Where(path, node) + ": " + full + " = " + FormatNumber(plan.shrink) + " must be in (0, 1]");
      } else if (k == "refine") {
        const std::string refine = String(node, full, path);
        if (refine != "design" && refine != "secant")
          throw UserError(Where(path, node) + ": " + full + " = '" + refine + "' must be design or secant");
        plan.refine = refine == "secant" ? calibration::RefineMethod::kSecant : calibration::RefineMethod::kDesign;
      } else if (k == "search_in_band_units") {
        plan.search_in_band_units = Bool(node, full, path);
      } else if (k == "pool_earlier_runs") {
        plan.pool_earlier_runs = Bool(node, full, path);
      } else if (k == "common_packings") {
        const auto v = Integer(node, full, path);
        if (v < 0 || v > 50)
          throw UserError(Where(path, node) + ": " + full + " = " + std::to_string(v) + " must be in 0..50 (0: a packing per design run)");
        plan.common_packings = static_cast<int>(v);
      } else if (k == "level_pellets") {
        const auto v = Integer(node, full, path);
        if (v < 0 || v > 500)
          throw UserError(Where(path, node) + ": " + full + " = " + std::to_string(v) + " must be in 0..500 (0: no level pellets)");
        plan.level_pellets = static_cast<int>(v);
      } else if (k == "seed") {
        const auto v = Integer(node, full, path);
        if (v < 0) throw UserError(Where(path, node) + ": " + full + " = " + std::to_string(v) + " must be >= 0");
        plan.seed = static_cast<std::uint64_t>(v);
      } else if (k == "alpha") {
        if (const auto s = node.value_exact<std::string>()) {
          if (*s == "rotatable") plan.design.alpha_rule = doe::AlphaRule::kRotatable;
          else if (*s == "face") plan.design.alpha_rule = doe::AlphaRule::kFaceCentred;
          else throw UserError(Where(path, node) + ": " + full + " = '" + *s + "' must be rotatable, face or a number");
        } else {
          plan.design.alpha_rule = doe::AlphaRule::kCustom;
          plan.design.alpha = Real(node, full, path);
        }
      } else if (k == "centre_points") {
        const auto v = Integer(node, full, path);
        if (v < -1 || v > 100) throw UserError(Where(path, node) + ": " + full + " = " + std::to_string(v) + " must be -1 (automatic) or 0..100");
        plan.design.centre_points = static_cast<int>(v);
      } else if (k == "region") {
        const std::string region = String(node, full, path);
        if (region != "box" && region != "sphere") throw UserError(Where(path, node) + ": " + full + " = '" + region + "' must be box or sphere");
        plan.region = region == "sphere" ? optimize::Region::kBoxAndSphere : optimize::Region::kBox;
      } else {
        throw UserError(Where(path, node) + ": unknown key '" + full +
                        "' (keys: loading, replicates, max_replicates, confidence, verification, confirm_on_fresh_seeds, correct_confirmation_looks, futility_stop, futility_power, require_quasi_static, quasi_static_reruns, tolerance_percent, max_rounds, shrink, refine, search_in_band_units, pool_earlier_runs, common_packings, level_pellets, seed, alpha, centre_points, region)");
      }
    }
    if (plan.verification == calibration::VerificationRule::kSpend && !confirmation_key.empty())
      throw UserError(Where(path, *verification_node) + ": " + confirmation_key +
                      " has no effect with campaign.verification = 'spend' (each round's own pellets decide; remove it)");
  }

  // [simulation] is a complete `simulate` configuration; it is resolved by the same loader.
  toml::table simulation;
  if (auto* s = root["simulation"].as_table()) simulation = std::move(*s);  // keeps source lines
  const toml::table simulation_unresolved = simulation;  // the base of [moisture.N.simulation]
  RefuseBondFactorKeys(simulation_unresolved, "simulation", "[factors.*]", path);
  const bool judge_second_given = static_cast<bool>(simulation["quasi_static"]["judge_second_compression"]);
  c.simulation = ResolveSimulateTable(simulation, path, /*validate=*/false);  // at the design centre, below
  plan.simulation = c.simulation.simulation;
  const core::Loading loading = loadings.front();  // also of [moisture.N.simulation]; SetLoadings below sets the rest

  const toml::node_view<toml::node> factors = root["factors"];
  if (!factors) throw UserError(path + ": [factors] is missing (" + FactorList() + ")");
  const toml::table& factor_table = AsTable(*factors.node(), "factors", path);
  plan.factors = ReadFactorSet(factor_table, path);
  plan.design.num_factors = static_cast<int>(plan.factors.size());
  plan.default_levels.assign(plan.factors.size(), {});
  ReadFactorLevels(factor_table, "factors.", path, plan.factors, plan.default_levels, true);
  RefuseFactorKeys(simulation_unresolved, "simulation", plan.factors, path);
  RequireValidAtCentre(plan.simulation, plan.factors, plan.default_levels, path);
  std::map<int, bool> moisture_judge_second_given;
  if (const auto* moisture = root["moisture"].as_table()) {
    for (const auto& [key, node] : *moisture) {
      const std::string m(key.str());
      int value = 0;
      try {
        std::size_t used = 0;
        value = std::stoi(m, &used);
        if (used != m.size()) throw std::invalid_argument(m);
      } catch (const std::exception&) {
        throw UserError(Where(path, node) + ": [moisture." + m + "] must name a moisture content in percent, e.g. [moisture.10]");
      }
      DesignLevels levels = plan.default_levels;
      for (const auto& [sub, subnode] : AsTable(node, "moisture." + m, path)) {
        if (sub.str() == "factors") {
          ReadFactorLevels(AsTable(subnode, "moisture." + m + ".factors", path), "moisture." + m + ".factors.", path,
                           plan.factors, levels, false);
        } else if (sub.str() == "simulation") {
          // The moisture content's material: its keys replace [simulation]'s, the rest is shared.
          const toml::table& over = AsTable(subnode, "moisture." + m + ".simulation", path);
          if (over["pellet"]["preset"])
            throw UserError(Where(path, subnode) + ": moisture." + m + ".simulation may not set pellet.preset "
                            "(the preset is the campaign's)");
          RefuseBondFactorKeys(over, "moisture." + m + ".simulation", "[moisture." + m + ".factors.*]", path);
          RefuseFactorKeys(over, "moisture." + m + ".simulation", plan.factors, path);
          toml::table merged = simulation_unresolved;
          MergeSimulateTable(merged, over);
          SimulateInputs inputs = ResolveSimulateTable(merged, path + " [moisture." + m + ".simulation]", /*validate=*/false);
          inputs.simulation.pellet.loading = loading;
          moisture_judge_second_given[value] = static_cast<bool>(merged["quasi_static"]["judge_second_compression"]);
          plan.simulation_by_moisture[value] = inputs.simulation;
        } else {
          throw UserError(Where(path, subnode) + ": unknown key 'moisture." + m + "." + std::string(sub.str()) +
                          "' (expected factors, simulation)");
        }
      }
      plan.levels_by_moisture[value] = levels;
      if (const auto it = plan.simulation_by_moisture.find(value); it != plan.simulation_by_moisture.end())
        RequireValidAtCentre(it->second, plan.factors, levels, path + " [moisture." + m + ".simulation]");
    }
  }

  const auto* responses = root["responses"].as_table();
  if (!responses || responses->empty())
    throw UserError(path + ": [responses] is missing: map each measured column to a simulated metric, e.g. hardness_N = { metric = \"hardness\", weight = 1 }");
  for (const auto& [key, node] : *responses) {
    calibration::ResponseMapping r;
    r.column = std::string(key.str());
    const std::string full = "responses." + r.column;
    std::string metric;
    if (const auto s = node.value_exact<std::string>()) {
      metric = *s;
    } else {
      for (const auto& [field, value] : AsTable(node, full, path)) {
        const std::string f(field.str());
        if (f == "metric") metric = String(value, full + ".metric", path);
        else if (f == "weight") {
          r.weight = Real(value, full + ".weight", path);
          if (r.weight < 0) throw UserError(Where(path, value) + ": " + full + ".weight = " + FormatNumber(r.weight) + " must be >= 0");
        } else if (f == "tolerance_percent") {
          r.tolerance_percent = Real(value, full + ".tolerance_percent", path);
          if (!(r.tolerance_percent > 0) || !std::isfinite(r.tolerance_percent))
            throw UserError(Where(path, value) + ": " + full + ".tolerance_percent = " + FormatNumber(r.tolerance_percent) +
                            " must be > 0");
        } else throw UserError(Where(path, value) + ": unknown key '" + full + "." + f + "' (expected metric, weight, tolerance_percent)");
      }
    }
    r.metric = core::FindMetric(metric);
    if (!r.metric) {
      std::string names;
      for (const auto& m : core::TpaMetricTable()) names += (names.empty() ? "" : ", ") + std::string(m.name);
      throw UserError(Where(path, node) + ": " + full + ": unknown metric '" + metric + "' (metrics: " + names + ")");
    }
    plan.responses.push_back(r);
  }
  // Every measured column's unit must be its metric's report unit: the campaign compares
  // numbers, so a column in another unit would be matched off by the unit's factor.
  for (const auto& r : plan.responses) {
    const auto underscore = r.column.rfind('_');
    const std::string unit = underscore == std::string::npos ? "" : r.column.substr(underscore + 1);
    if (r.metric->report_unit != "-" && unit != r.metric->report_unit)
      throw UserError(path + ": responses." + r.column + " is matched to metric '" + std::string(r.metric->name) +
                      "' reported in " + std::string(r.metric->report_unit) + "; name the measured column with that unit (e.g. " +
                      r.column.substr(0, underscore) + "_" + std::string(r.metric->report_unit) + ")");
  }
  // A run must be quasi-static where its matched responses are measured: the second
  // compression is judged when a target is built on it (springiness, gumminess, ...), unless
  // [simulation.quasi_static] says otherwise.
  bool second_needed = false;
  for (const auto& r : plan.responses) second_needed = second_needed || (r.matched() && r.metric->second_compression);
  if (!judge_second_given) {
    c.simulation.simulation.quasi_static.judge_second_compression = second_needed;
    plan.simulation.quasi_static.judge_second_compression = second_needed;
  }
  for (auto& [moisture, moisture_simulation] : plan.simulation_by_moisture)
    if (!moisture_judge_second_given[moisture]) moisture_simulation.quasi_static.judge_second_compression = second_needed;
  c.responses = plan.responses;
  SetLoadings(c, loadings);
  std::string error;
  if (!plan.IsValid(&error)) throw UserError(path + ": " + error);
  return c;
}

std::vector<calibration::MeasuredRow> LoadMeasurements(const std::string& path, const calibration::CampaignPlan& plan,
                                                       std::vector<std::string>* skipped) {
  // First pass: the header, to learn which optional columns (loading, SDs) are present. A joint
  // plan's responses share the file's columns: "radial_hardness_N" reads hardness_N of the
  // radial rows.
  const cli::Table header = ReadCsvTable(path, {"moisture_pct"});
  std::vector<std::string> numeric{"moisture_pct"};
  std::map<std::string, std::string> sd_column;  // by measured column
  std::set<std::string> not_measured;            // reported-only responses without a measured column
  for (const auto& r : plan.responses) {
    const std::string column = r.MeasuredColumn();
    if (header.ColumnIndex(column) < 0 && !r.matched()) {
      not_measured.insert(column);
      continue;
    }
    if (header.ColumnIndex(column) < 0) header.Column(column);  // throws naming the column
    if (std::find(numeric.begin(), numeric.end(), column) != numeric.end()) continue;
    numeric.push_back(column);
    const auto underscore = column.rfind('_');
    const std::string stem = underscore == std::string::npos ? column : column.substr(0, underscore);
    for (const std::string& candidate : {column + "_sd", stem + "_sd"})
      if (header.ColumnIndex(candidate) >= 0) {
        sd_column[column] = candidate;
        numeric.push_back(candidate);
        break;
      }
  }
  const cli::Table table = ReadCsvTable(path, numeric);
  const bool has_loading = table.ColumnIndex("loading") >= 0;
  std::vector<core::Loading> wanted = plan.loadings;
  if (wanted.empty()) wanted.push_back(plan.simulation.pellet.loading);
  if (wanted.size() > 1 && !has_loading)
    throw UserError(path + ": a joint calibration (loading " + std::string(calibration::LoadingName(wanted[0])) + "," +
                    std::string(calibration::LoadingName(wanted[1])) + ") needs a 'loading' column");
  std::string wanted_text;
  for (core::Loading l : wanted) wanted_text += (wanted_text.empty() ? "" : " and ") + std::string(calibration::LoadingName(l));
  std::map<int, calibration::MeasuredRow> by_moisture;
  std::vector<int> order;                          // moisture contents in file order
  std::map<int, std::set<std::string>> seen;       // moisture -> directions read
  const int moisture_col = table.ColumnIndex("moisture_pct");
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    const std::string where = path + ":" + std::to_string(table.line_numbers[r]);
    core::Loading loading = wanted.front();
    if (has_loading) {
      const std::string text = table.cells[r][static_cast<std::size_t>(table.ColumnIndex("loading"))];
      if (!calibration::LoadingFromName(text, &loading))
        throw UserError(where + ": column 'loading' value '" + text + "' must be axial or radial");
      if (std::find(wanted.begin(), wanted.end(), loading) == wanted.end()) continue;
    }
    const std::string direction(calibration::LoadingName(loading));
    const double m = table.rows[r][static_cast<std::size_t>(moisture_col)];
    if (!(m > 0 && m < 100) || std::abs(m - std::round(m)) > 1e-9)
      throw UserError(where + ": moisture_pct = " + FormatNumber(m) + " must be a whole percentage in 1..99");
    const int moisture = static_cast<int>(std::lround(m));
    if (!seen[moisture].insert(direction).second)
      throw UserError(where + ": moisture_pct = " + std::to_string(moisture) + " appears twice for " + direction + " loading");
    if (!by_moisture.count(moisture)) order.push_back(moisture);
    calibration::MeasuredRow& row = by_moisture[moisture];
    row.moisture_pct = moisture;
    for (const auto& resp : plan.responses) {
      if (resp.joint && resp.loading != loading) continue;
      const std::string column = resp.MeasuredColumn();
      if (not_measured.count(column)) continue;
      const double v = table.rows[r][static_cast<std::size_t>(table.ColumnIndex(column))];
      if (!(v > 0))
        throw UserError(where + ": column '" + column + "' = " + FormatNumber(v) + " must be > 0 (a measured target)");
      row.mean[resp.column] = v;
      if (sd_column.count(column)) {
        const double sd = table.rows[r][static_cast<std::size_t>(table.ColumnIndex(sd_column[column]))];
        if (!(sd >= 0))
          throw UserError(where + ": column '" + sd_column[column] + "' = " + FormatNumber(sd) +
                          " must be >= 0 (a standard deviation)");
        row.sd[resp.column] = sd;
      }
    }
  }
  std::vector<calibration::MeasuredRow> rows;
  for (int moisture : order) {
    // A joint calibration matches both directions: a moisture content with one row is not calibrated.
    if (seen[moisture].size() < wanted.size()) {
      std::string missing;
      for (core::Loading l : wanted)
        if (!seen[moisture].count(std::string(calibration::LoadingName(l)))) missing = calibration::LoadingName(l);
      if (skipped != nullptr)
        skipped->push_back(path + ": moisture " + std::to_string(moisture) + " % has no " + missing +
                           " row, so it is not calibrated against " + wanted_text + " loading");
      continue;
    }
    rows.push_back(by_moisture[moisture]);
  }
  if (rows.empty()) throw UserError(path + ": no rows for " + wanted_text + " loading");
  return rows;
}

}  // namespace pelletcal::cli
