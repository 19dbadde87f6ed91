#include "sim_config.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

#include <toml++/toml.h>

#include "common.h"
#include "pelletcal/base/units.h"

namespace pelletcal::cli {
namespace {

// Physical dimension of a key: its accepted units are those of the unit table
// (pelletcal/base/units.h), SI first. A key is written stem + "_" + unit key, e.g. diameter_m
// or diameter_mm (a dimensionless key is the bare stem); the loader converts to SI once.
using Dim = base::Dimension;

struct UnitVariant {
  std::string suffix;  // "_mm"; "" for a dimensionless key
  double to_si;
};

std::vector<UnitVariant> Variants(Dim dim) {
  std::vector<UnitVariant> variants;
  for (const base::Unit& unit : base::UnitsOf(dim))
    variants.push_back({unit.key.empty() ? std::string() : "_" + std::string(unit.key), unit.to_si});
  return variants;
}

enum class Kind { kReal, kInteger, kChoice, kBool };

struct KeyDef {
  std::string section;
  std::string stem;
  Dim dim = Dim::kNone;
  Kind kind = Kind::kReal;
  double& (*real)(SimulateInputs&) = nullptr;
  std::int64_t (*get_int)(const SimulateInputs&) = nullptr;
  void (*set_int)(SimulateInputs&, std::int64_t) = nullptr;
  std::int64_t int_min = 0, int_max = 0;
  std::vector<std::string> choices;
  std::string (*get_choice)(const SimulateInputs&) = nullptr;
  void (*set_choice)(SimulateInputs&, const std::string&) = nullptr;
  bool& (*flag)(SimulateInputs&) = nullptr;

  std::string Canonical() const { return stem + Variants(dim).front().suffix; }
  double Real(const SimulateInputs& in) const { return real(const_cast<SimulateInputs&>(in)); }
};

KeyDef RealKey(const char* section, const char* stem, Dim dim, double& (*ref)(SimulateInputs&)) {
  KeyDef d;
  d.section = section;
  d.stem = stem;
  d.dim = dim;
  d.kind = Kind::kReal;
  d.real = ref;
  return d;
}

KeyDef IntKey(const char* section, const char* stem, std::int64_t lo, std::int64_t hi,
              std::int64_t (*get)(const SimulateInputs&), void (*set)(SimulateInputs&, std::int64_t)) {
  KeyDef d;
  d.section = section;
  d.stem = stem;
  d.kind = Kind::kInteger;
  d.get_int = get;
  d.set_int = set;
  d.int_min = lo;
  d.int_max = hi;
  return d;
}

KeyDef ChoiceKey(const char* section, const char* stem, std::vector<std::string> choices,
                 std::string (*get)(const SimulateInputs&), void (*set)(SimulateInputs&, const std::string&)) {
  KeyDef d;
  d.section = section;
  d.stem = stem;
  d.kind = Kind::kChoice;
  d.choices = std::move(choices);
  d.get_choice = get;
  d.set_choice = set;
  return d;
}

KeyDef BoolKey(const char* section, const char* stem, bool& (*ref)(SimulateInputs&)) {
  KeyDef d;
  d.section = section;
  d.stem = stem;
  d.kind = Kind::kBool;
  d.flag = ref;
  return d;
}

template <core::Material core::SimulationConfig::*kMaterial>
void AddMaterialKeys(std::vector<KeyDef>& defs, const char* section) {
  defs.push_back(RealKey(section, "density", Dim::kDensity,
                         [](SimulateInputs& s) -> double& { return (s.simulation.*kMaterial).density_kg_m3; }));
  defs.push_back(RealKey(section, "youngs_modulus", Dim::kStress,
                         [](SimulateInputs& s) -> double& { return (s.simulation.*kMaterial).youngs_modulus_pa; }));
  defs.push_back(RealKey(section, "poisson_ratio", Dim::kNone,
                         [](SimulateInputs& s) -> double& { return (s.simulation.*kMaterial).poisson_ratio; }));
  defs.push_back(RealKey(section, "restitution", Dim::kNone,
                         [](SimulateInputs& s) -> double& { return (s.simulation.*kMaterial).restitution; }));
  defs.push_back(RealKey(section, "friction_sliding", Dim::kNone,
                         [](SimulateInputs& s) -> double& { return (s.simulation.*kMaterial).friction_sliding; }));
  defs.push_back(RealKey(section, "friction_rolling", Dim::kNone,
                         [](SimulateInputs& s) -> double& { return (s.simulation.*kMaterial).friction_rolling; }));
}

// The one table of configuration keys, in the order they are reported.
const std::vector<KeyDef>& KeyTable() {
  static const std::vector<KeyDef> defs = [] {
    std::vector<KeyDef> d;
    AddMaterialKeys<&core::SimulationConfig::particle>(d, "particle");
    AddMaterialKeys<&core::SimulationConfig::plate>(d, "plate");
    d.push_back(RealKey("plate", "liquid_bridge_tension", Dim::kSurfaceTension,
                        [](SimulateInputs& s) -> double& { return s.simulation.plate_bridge.surface_tension_n_m; }));
    d.push_back(RealKey("plate", "liquid_bridge_volume_fraction", Dim::kNone,
                        [](SimulateInputs& s) -> double& { return s.simulation.plate_bridge.volume_fraction; }));

    d.push_back(RealKey("bond", "normal_stiffness", Dim::kStiffnessPerArea,
                        [](SimulateInputs& s) -> double& { return s.simulation.bond.normal_stiffness_n_m3; }));
    d.push_back(RealKey("bond", "shear_stiffness", Dim::kStiffnessPerArea,
                        [](SimulateInputs& s) -> double& { return s.simulation.bond.shear_stiffness_n_m3; }));
    d.push_back(RealKey("bond", "critical_normal_stress", Dim::kStress,
                        [](SimulateInputs& s) -> double& { return s.simulation.bond.critical_normal_stress_pa; }));
    d.push_back(RealKey("bond", "critical_shear_stress", Dim::kStress,
                        [](SimulateInputs& s) -> double& { return s.simulation.bond.critical_shear_stress_pa; }));
    d.push_back(RealKey("bond", "disc_scale", Dim::kNone,
                        [](SimulateInputs& s) -> double& { return s.simulation.bond.disc_scale; }));
    d.push_back(RealKey("bond", "creation_scale", Dim::kNone,
                        [](SimulateInputs& s) -> double& { return s.simulation.bond.creation_scale; }));
    d.push_back(RealKey("bond", "damping_ratio", Dim::kNone,
                        [](SimulateInputs& s) -> double& { return s.simulation.bond.damping_ratio; }));
    d.push_back(RealKey("bond", "coordination", Dim::kNone,
                        [](SimulateInputs& s) -> double& { return s.simulation.bond.coordination; }));
    d.push_back(RealKey("bond", "yield_stress", Dim::kStress,
                        [](SimulateInputs& s) -> double& { return s.simulation.bond.yield_stress_pa; }));
    d.push_back(RealKey("bond", "yield_ratio", Dim::kNone,
                        [](SimulateInputs& s) -> double& { return s.simulation.bond.yield_ratio; }));
    d.push_back(RealKey("bond", "hardening_ratio", Dim::kNone,
                        [](SimulateInputs& s) -> double& { return s.simulation.bond.hardening_ratio; }));
    d.push_back(RealKey("bond", "residual_ratio", Dim::kNone,
                        [](SimulateInputs& s) -> double& { return s.simulation.bond.residual_ratio; }));
    d.push_back(RealKey("bond", "plateau_ratio", Dim::kNone,
                        [](SimulateInputs& s) -> double& { return s.simulation.bond.plateau_ratio; }));
    d.push_back(RealKey("bond", "damage_ratio", Dim::kNone,
                        [](SimulateInputs& s) -> double& { return s.simulation.bond.damage_ratio; }));
    d.push_back(RealKey("bond", "creep_ratio", Dim::kNone,
                        [](SimulateInputs& s) -> double& { return s.simulation.bond.creep_ratio; }));
    d.push_back(RealKey("bond", "creep_time", Dim::kTime,
                        [](SimulateInputs& s) -> double& { return s.simulation.bond.creep_time_s; }));

    d.push_back(RealKey("calibration", "bond_stiffness", Dim::kStiffnessPerArea,
                        [](SimulateInputs& s) -> double& { return s.calibration.bond_stiffness_n_m3; }));
    d.push_back(RealKey("calibration", "critical_stress", Dim::kStress,
                        [](SimulateInputs& s) -> double& { return s.calibration.critical_stress_pa; }));
    d.push_back(RealKey("calibration", "bond_radius_scale", Dim::kNone,
                        [](SimulateInputs& s) -> double& { return s.calibration.bond_radius_scale; }));

    d.push_back(ChoiceKey(
        "pellet", "preset", {"sample", "paper"}, [](const SimulateInputs& s) { return s.pellet_preset; },
        [](SimulateInputs& s, const std::string& v) {
          s.pellet_preset = v;
          s.simulation.pellet = v == "paper" ? core::PaperPelletPreset() : core::SamplePelletPreset();
        }));
    d.push_back(RealKey("pellet", "diameter", Dim::kLength,
                        [](SimulateInputs& s) -> double& { return s.simulation.pellet.diameter_m; }));
    d.push_back(RealKey("pellet", "height", Dim::kLength,
                        [](SimulateInputs& s) -> double& { return s.simulation.pellet.height_m; }));
    d.push_back(RealKey("pellet", "particle_radius", Dim::kLength,
                        [](SimulateInputs& s) -> double& { return s.simulation.pellet.particle_radius_m; }));
    d.push_back(RealKey("pellet", "radius_spread", Dim::kNone,
                        [](SimulateInputs& s) -> double& { return s.simulation.pellet.radius_spread; }));
    d.push_back(IntKey(
        "pellet", "particle_count", INT_MIN, INT_MAX,
        [](const SimulateInputs& s) -> std::int64_t { return s.simulation.pellet.particle_count; },
        [](SimulateInputs& s, std::int64_t v) { s.simulation.pellet.particle_count = static_cast<int>(v); }));
    d.push_back(RealKey("pellet", "solid_fraction", Dim::kNone,
                        [](SimulateInputs& s) -> double& { return s.simulation.pellet.solid_fraction; }));
    d.push_back(IntKey(
        "pellet", "seed", 0, INT64_MAX,
        [](const SimulateInputs& s) -> std::int64_t { return static_cast<std::int64_t>(s.simulation.pellet.seed); },
        [](SimulateInputs& s, std::int64_t v) { s.simulation.pellet.seed = static_cast<std::uint64_t>(v); }));
    d.push_back(ChoiceKey(
        "pellet", "packing", {"carved", "mould"},
        [](const SimulateInputs& s) -> std::string {
          return s.simulation.pellet.packing == core::PackingMethod::kMould ? "mould" : "carved";
        },
        [](SimulateInputs& s, const std::string& v) {
          s.simulation.pellet.packing = v == "mould" ? core::PackingMethod::kMould : core::PackingMethod::kCarved;
        }));
    d.push_back(ChoiceKey(
        "pellet", "loading", {"axial", "radial"},
        [](const SimulateInputs& s) -> std::string {
          return s.simulation.pellet.loading == core::Loading::kRadial ? "radial" : "axial";
        },
        [](SimulateInputs& s, const std::string& v) {
          s.simulation.pellet.loading = v == "radial" ? core::Loading::kRadial : core::Loading::kAxial;
        }));

    d.push_back(RealKey("tpa", "strain", Dim::kNone, [](SimulateInputs& s) -> double& { return s.simulation.tpa.strain; }));
    d.push_back(RealKey("tpa", "plate_speed", Dim::kSpeed,
                        [](SimulateInputs& s) -> double& { return s.simulation.tpa.plate_speed_m_s; }));
    d.push_back(RealKey("tpa", "instrument_speed", Dim::kSpeed,
                        [](SimulateInputs& s) -> double& { return s.simulation.tpa.instrument_speed_m_s; }));
    d.push_back(RealKey("tpa", "wait", Dim::kTime, [](SimulateInputs& s) -> double& { return s.simulation.tpa.wait_s; }));
    d.push_back(RealKey("tpa", "sampling_interval", Dim::kTime,
                        [](SimulateInputs& s) -> double& { return s.simulation.tpa.sampling_interval_s; }));
    d.push_back(RealKey("tpa", "trigger_force", Dim::kForce,
                        [](SimulateInputs& s) -> double& { return s.simulation.tpa.trigger_force_n; }));
    d.push_back(RealKey("tpa", "clear_speed_factor", Dim::kNone,
                        [](SimulateInputs& s) -> double& { return s.simulation.tpa.clear_speed_factor; }));

    d.push_back(RealKey("numerics", "time_step", Dim::kTime,
                        [](SimulateInputs& s) -> double& { return s.simulation.numerics.time_step_s; }));
    d.push_back(RealKey("numerics", "safety_factor", Dim::kNone,
                        [](SimulateInputs& s) -> double& { return s.simulation.numerics.safety_factor; }));
    d.push_back(RealKey("numerics", "mass_scaling", Dim::kNone,
                        [](SimulateInputs& s) -> double& { return s.simulation.numerics.mass_scaling; }));
    d.push_back(RealKey("numerics", "rotational_inertia_scaling", Dim::kNone, [](SimulateInputs& s) -> double& {
      return s.simulation.numerics.rotational_inertia_scaling;
    }));
    d.push_back(RealKey("numerics", "gravity", Dim::kAcceleration,
                        [](SimulateInputs& s) -> double& { return s.simulation.numerics.gravity_m_s2; }));
    d.push_back(RealKey("numerics", "skin_fraction", Dim::kNone,
                        [](SimulateInputs& s) -> double& { return s.simulation.numerics.skin_fraction; }));
    d.push_back(RealKey("numerics", "local_damping", Dim::kNone,
                        [](SimulateInputs& s) -> double& { return s.simulation.numerics.local_damping; }));
    d.push_back(IntKey(
        "numerics", "threads", INT_MIN, INT_MAX,
        [](const SimulateInputs& s) -> std::int64_t { return s.simulation.numerics.threads; },
        [](SimulateInputs& s, std::int64_t v) { s.simulation.numerics.threads = static_cast<int>(v); }));
    d.push_back(IntKey(
        "numerics", "snapshot_every_steps", INT_MIN, INT_MAX,
        [](const SimulateInputs& s) -> std::int64_t { return s.simulation.numerics.snapshot_every_steps; },
        [](SimulateInputs& s, std::int64_t v) { s.simulation.numerics.snapshot_every_steps = static_cast<int>(v); }));
    d.push_back(IntKey(
        "numerics", "max_steps", 1, INT64_MAX,
        [](const SimulateInputs& s) -> std::int64_t { return s.simulation.numerics.max_steps; },
        [](SimulateInputs& s, std::int64_t v) { s.simulation.numerics.max_steps = v; }));
    d.push_back(RealKey("numerics", "max_particle_steps", Dim::kNone,
                        [](SimulateInputs& s) -> double& { return s.simulation.numerics.max_particle_steps; }));

    d.push_back(RealKey("analysis", "averaging_window", Dim::kTime,
                        [](SimulateInputs& s) -> double& { return s.simulation.analysis.averaging_window_s; }));
    d.push_back(RealKey("analysis", "fracturability_drop", Dim::kNone,
                        [](SimulateInputs& s) -> double& { return s.simulation.analysis.fracturability_drop; }));
    d.push_back(ChoiceKey(
        "analysis", "areas", {"down-up", "downstroke"},
        [](const SimulateInputs& s) { return AreaConventionName(s.simulation.analysis.areas); },
        [](SimulateInputs& s, const std::string& v) { s.simulation.analysis.areas = ParseAreaConvention(v, "analysis.areas"); }));
    d.push_back(ChoiceKey(
        "analysis", "trigger_position", {"interpolated", "sample"},
        [](const SimulateInputs& s) { return TriggerPositionName(s.simulation.analysis.trigger_position); },
        [](SimulateInputs& s, const std::string& v) {
          s.simulation.analysis.trigger_position = ParseTriggerPosition(v, "analysis.trigger_position");
        }));

    d.push_back(RealKey("quasi_static", "max_inertial_number", Dim::kNone,
                        [](SimulateInputs& s) -> double& { return s.simulation.quasi_static.max_inertial_number; }));
    d.push_back(RealKey("quasi_static", "max_force_imbalance", Dim::kNone,
                        [](SimulateInputs& s) -> double& { return s.simulation.quasi_static.max_force_imbalance; }));
    d.push_back(RealKey("quasi_static", "max_kinetic_to_work", Dim::kNone,
                        [](SimulateInputs& s) -> double& { return s.simulation.quasi_static.max_kinetic_to_work; }));
    d.push_back(ChoiceKey(
        "quasi_static", "kinetic_statistic", {"mean", "max"},
        [](const SimulateInputs& s) { return std::string(core::KineticStatisticName(s.simulation.quasi_static.kinetic_statistic)); },
        [](SimulateInputs& s, const std::string& v) {
          s.simulation.quasi_static.kinetic_statistic = v == "max" ? core::KineticStatistic::kMax : core::KineticStatistic::kMean;
        }));
    d.push_back(BoolKey("quasi_static", "judge_second_compression",
                        [](SimulateInputs& s) -> bool& { return s.simulation.quasi_static.judge_second_compression; }));
    return d;
  }();
  return defs;
}

const std::vector<std::string>& SectionNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const KeyDef& d : KeyTable())
      if (std::find(n.begin(), n.end(), d.section) == n.end()) n.push_back(d.section);
    return n;
  }();
  return names;
}

// Bond keys that [calibration] sets through ToBondParameters; giving both is ambiguous.
bool SetByCalibration(const KeyDef& d) {
  return d.section == "bond" && (d.stem == "normal_stiffness" || d.stem == "shear_stiffness" ||
                                 d.stem == "critical_normal_stress" || d.stem == "critical_shear_stress" ||
                                 d.stem == "disc_scale");
}

struct KeyMatch {
  const KeyDef* def = nullptr;
  double to_si = 1.0;
};

const std::map<std::string, KeyMatch>& KeyIndex() {
  static const std::map<std::string, KeyMatch> index = [] {
    std::map<std::string, KeyMatch> m;
    for (const KeyDef& d : KeyTable())
      for (const UnitVariant& v : Variants(d.dim)) m[d.section + "." + d.stem + v.suffix] = {&d, v.to_si};
    return m;
  }();
  return index;
}

std::size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

std::string Suggest(const std::string& unknown, const std::vector<std::string>& known) {
  std::string best;
  std::size_t best_distance = SIZE_MAX;
  for (const std::string& k : known) {
    const std::size_t d = EditDistance(unknown, k);
    if (d < best_distance) {
      best_distance = d;
      best = k;
    }
  }
  // Only a plausible typo is worth suggesting.
  if (best.empty() || best_distance > std::max<std::size_t>(3, unknown.size() / 3)) return "";
  return "; did you mean '" + best + "'?";
}

std::string NodeText(const toml::node& node) {
  std::ostringstream s;
  node.visit([&](const auto& v) { s << v; });
  std::string text = s.str();
  std::replace(text.begin(), text.end(), '\n', ' ');
  return text;
}

std::string Origin(const toml::node& node, const std::string& source) {
  const toml::source_region& r = node.source();
  if (r.path && *r.path == "--set") return "--set";
  return r.begin.line > 0 ? source + ":" + std::to_string(r.begin.line) : source;
}

const char* TypeName(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a number";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    default: return "a date/time";
  }
}

// Applies one key's value. `to_si` converts the key's unit to SI.
void ApplyValue(const KeyDef& def, double to_si, const std::string& key, const toml::node& node,
                const std::string& origin, SimulateInputs* in) {
  const std::string what = origin + ": " + key + " = " + NodeText(node);
  switch (def.kind) {
    case Kind::kReal: {
      if (!node.is_number()) throw UserError(what + " must be a number, not " + TypeName(node));
      // An integer beyond 2^53 has no exact double, so toml++'s value<double>() is empty;
      // the nearest double is what a real-valued key means.
      const double v = node.is_integer() ? static_cast<double>(node.as_integer()->get())
                                         : node.as_floating_point()->get();
      if (!std::isfinite(v)) throw UserError(what + " is not a finite number");
      def.real(*in) = v * to_si;
      return;
    }
    case Kind::kInteger: {
      if (!node.is_integer()) throw UserError(what + " must be an integer, not " + TypeName(node));
      const std::int64_t v = node.as_integer()->get();
      if (v < def.int_min || v > def.int_max)
        throw UserError(what + " is out of range [" + std::to_string(def.int_min) + ", " +
                        std::to_string(def.int_max) + "]");
      def.set_int(*in, v);
      return;
    }
    case Kind::kChoice: {
      if (!node.is_string()) throw UserError(what + " must be a string, not " + TypeName(node));
      const std::string v = node.as_string()->get();
      if (std::find(def.choices.begin(), def.choices.end(), v) == def.choices.end()) {
        std::string list;
        for (const auto& c : def.choices) list += (list.empty() ? "\"" : ", \"") + c + "\"";
        throw UserError(what + " must be one of " + list);
      }
      def.set_choice(*in, v);
      return;
    }
    case Kind::kBool: {
      if (!node.is_boolean()) throw UserError(what + " must be true or false, not " + TypeName(node));
      def.flag(*in) = node.as_boolean()->get();
      return;
    }
  }
}

// Removes `def`'s quantity from `section` in every unit it may be written in.
void EraseEveryUnit(toml::table& section, const KeyDef& def) {
  for (const UnitVariant& v : Variants(def.dim)) section.erase(def.stem + v.suffix);
}

std::string UnknownKeyMessage(const std::string& full_key) {
  std::vector<std::string> known;
  for (const auto& [k, m] : KeyIndex()) known.push_back(k);
  return "unknown key '" + full_key + "'" + Suggest(full_key, known);
}

// Puts each "--set section.key=value" into the document, replacing the same quantity in any
// unit the file used.
void ApplyOverrides(toml::table& root, const std::vector<std::string>& overrides) {
  for (const std::string& item : overrides) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0)
      throw UserError("--set '" + item + "': expected section.key=value");
    const std::string full_key = item.substr(0, eq);
    const std::string text = item.substr(eq + 1);
    const auto dot = full_key.find('.');
    if (dot == std::string::npos) throw UserError("--set '" + item + "': the key must be section.key");
    const auto match = KeyIndex().find(full_key);
    if (match == KeyIndex().end()) throw UserError("--set: " + UnknownKeyMessage(full_key));
    const KeyDef& def = *match->second.def;
    const std::string key = full_key.substr(dot + 1);

    // The value is TOML (numbers, quoted strings, nan); anything else is a bare word, taken
    // as a string. Either way it is parsed with "--set" as its source (moved, not copied, so
    // the source survives) and messages point at the command line.
    toml::table parsed;
    try {
      parsed = toml::parse("v = " + text, std::string_view("--set"));
    } catch (const toml::parse_error&) {
      std::string quoted = "\"";
      for (char c : text) {
        if (c == '"' || c == '\\') quoted += '\\';
        quoted += c;
      }
      try {
        parsed = toml::parse("v = " + quoted + "\"", std::string_view("--set"));
      } catch (const toml::parse_error&) {
        throw UserError("--set '" + item + "': the value is neither TOML nor a plain word");
      }
    }
    if (!root.contains(def.section)) root.insert(def.section, toml::table{});
    toml::table* section = root[def.section].as_table();
    if (section == nullptr) throw UserError("--set " + full_key + ": '" + def.section + "' is not a table in the file");
    EraseEveryUnit(*section, def);
    toml::node* value = parsed.get("v");
    if (value == nullptr) throw UserError("--set '" + item + "': no value after '='");
    value->visit([&](auto& v) { section->insert_or_assign(key, std::move(v)); });
  }
}

SimulateInputs Resolve(toml::table& root, const std::string& source, bool validate = true) {
  struct Entry {
    const KeyDef* def;
    double to_si;
    std::string key;  // section.key as written
    const toml::node* node;
  };
  std::vector<Entry> entries;
  for (auto&& [section_key, section_node] : root) {
    const std::string section(section_key.str());
    if (std::find(SectionNames().begin(), SectionNames().end(), section) == SectionNames().end()) {
      if (!section_node.is_table()) {
        std::string hint = "; keys belong to a section such as [pellet]";
        for (const auto& [known, match] : KeyIndex()) {
          if (known.substr(known.find('.') + 1) == section) {
            hint = "; did you mean '" + known + "' (key " + section + " in [" + match.def->section + "])?";
            break;
          }
        }
        throw UserError(Origin(section_node, source) + ": top-level key '" + section + "' is not allowed" + hint);
      }
      throw UserError(Origin(section_node, source) + ": unknown section [" + section + "]" +
                      Suggest(section, SectionNames()));
    }
    const toml::table* table = section_node.as_table();
    if (table == nullptr)
      throw UserError(Origin(section_node, source) + ": '" + section + "' must be a section ([" + section + "])");
    for (auto&& [key, node] : *table) {
      const std::string full_key = section + "." + std::string(key.str());
      const auto match = KeyIndex().find(full_key);
      if (match == KeyIndex().end()) throw UserError(Origin(node, source) + ": " + UnknownKeyMessage(full_key));
      for (const Entry& e : entries) {
        if (e.def == match->second.def)
          throw UserError(Origin(node, source) + ": " + full_key + " and " + e.key +
                          " set the same quantity; keep one");
      }
      entries.push_back({match->second.def, match->second.to_si, full_key, &node});
    }
  }

  SimulateInputs in;
  in.source = source;
  // The preset replaces the whole pellet block, so it goes first and explicit keys refine it.
  std::stable_partition(entries.begin(), entries.end(), [](const Entry& e) {
    return e.def->section == "pellet" && e.def->stem == "preset";
  });
  for (const Entry& e : entries) ApplyValue(*e.def, e.to_si, e.key, *e.node, Origin(*e.node, source), &in);

  std::vector<const Entry*> calibration, calibrated_bond;
  for (const Entry& e : entries) {
    if (e.def->section == "calibration") calibration.push_back(&e);
    if (SetByCalibration(*e.def)) calibrated_bond.push_back(&e);
  }
  if (!calibration.empty()) {
    if (!calibrated_bond.empty())
      throw UserError(Origin(*calibrated_bond.front()->node, source) + ": " + calibrated_bond.front()->key +
                      " conflicts with [calibration], which sets the bond stiffness, strength and disc scale; keep one");
    if (calibration.size() != 3) {
      std::string missing;
      for (const KeyDef& d : KeyTable()) {
        if (d.section != "calibration") continue;
        bool given = false;
        for (const Entry* e : calibration) given = given || e->def == &d;
        if (!given) missing += (missing.empty() ? "" : ", ") + d.Canonical();
      }
      throw UserError(source + ": [calibration] must give all three factors; missing " + missing);
    }
    in.calibration_given = true;
    in.simulation.bond = core::ToBondParameters(in.calibration, in.simulation.bond);
  }

  std::string error;
  if (validate && !in.simulation.IsValid(&error)) throw UserError(source + ": invalid configuration: " + error);
  return in;
}

std::string ParseErrorMessage(const toml::parse_error& e, const std::string& source) {
  std::string message(e.description());
  std::replace(message.begin(), message.end(), '\n', ' ');
  const auto& where = e.source().begin;
  return source + ":" + std::to_string(where.line) + ":" + std::to_string(where.column) + ": TOML syntax error: " +
         message;
}

}  // namespace

void MergeSimulateTable(toml::table& root, const toml::table& over) {
  for (const auto& [section_key, section_node] : over) {
    const toml::table* over_section = section_node.as_table();
    toml::table* section = root[section_key].as_table();
    if (over_section == nullptr || section == nullptr) {  // a new section, or a mistake Resolve reports
      root.insert_or_assign(section_key, section_node);
      continue;
    }
    // First drop every quantity `over` names, in any unit, then insert: two units of one
    // quantity inside `over` itself stay a conflict that Resolve reports.
    for (const auto& [key, node] : *over_section) {
      const auto match = KeyIndex().find(std::string(section_key.str()) + "." + std::string(key.str()));
      if (match != KeyIndex().end()) EraseEveryUnit(*section, *match->second.def);
    }
    for (const auto& [key, node] : *over_section) section->insert_or_assign(key, node);
  }
}

SimulateInputs ParseSimulateConfig(const std::string& toml_text, const std::string& source_name,
                                   const std::vector<std::string>& overrides) {
  toml::table root;
  try {
    root = toml::parse(toml_text, std::string_view(source_name));
  } catch (const toml::parse_error& e) {
    throw UserError(ParseErrorMessage(e, source_name));
  }
  ApplyOverrides(root, overrides);
  return Resolve(root, source_name);
}

SimulateInputs ResolveSimulateTable(toml::table& table, const std::string& source_name, bool validate) {
  return Resolve(table, source_name, validate);
}

SimulateInputs LoadSimulateConfig(const std::string& path, const std::vector<std::string>& overrides) {
  std::error_code ec;
  if (!IsStdStream(path) && !std::filesystem::exists(path, ec)) throw UserError(path + ": no such file");
  if (!IsStdStream(path) && std::filesystem::is_directory(path, ec))
    throw UserError(path + ": is a directory, not a configuration file");
  // Read first, so an unreadable file is reported as such, not as a syntax error at 0:0.
  std::string text = ReadInputFile(path, "");
  if (text.rfind("\xEF\xBB\xBF", 0) == 0) text.erase(0, 3);  // toml++ also skips it; kept explicit
  toml::table root;
  try {
    root = toml::parse(text, std::string_view(path));
  } catch (const toml::parse_error& e) {
    throw UserError(ParseErrorMessage(e, path));
  }
  ApplyOverrides(root, overrides);
  return Resolve(root, path);
}

namespace {
bool Reported(const KeyDef& d, const SimulateInputs& in) {
  if (d.section == "calibration") return in.calibration_given;
  if (d.section == "pellet" && d.stem == "preset") return !in.pellet_preset.empty();
  return true;
}
}  // namespace

std::vector<Setting> FlattenSimulateInputs(const SimulateInputs& in) {
  std::vector<Setting> out;
  for (const KeyDef& d : KeyTable()) {
    if (!Reported(d, in)) continue;
    const std::string key = d.section + "." + d.Canonical();
    switch (d.kind) {
      case Kind::kReal: out.push_back({key, d.Real(in)}); break;
      case Kind::kInteger: out.push_back({key, d.get_int(in)}); break;
      case Kind::kChoice: out.push_back({key, d.get_choice(in)}); break;
      case Kind::kBool: out.push_back({key, d.flag(const_cast<SimulateInputs&>(in))}); break;
    }
  }
  return out;
}

nlohmann::json SimulateInputsToJson(const SimulateInputs& in) {
  nlohmann::json j = nlohmann::json::object();
  for (const std::string& section : SectionNames()) {
    if (section == "calibration" && !in.calibration_given) continue;
    j[section] = nlohmann::json::object();
  }
  for (const Setting& s : FlattenSimulateInputs(in)) {
    const auto dot = s.key.find('.');
    nlohmann::json& section = j[s.key.substr(0, dot)];
    std::visit([&](const auto& v) { section[s.key.substr(dot + 1)] = v; }, s.value);
  }
  return j;
}

std::string SimulateInputsToToml(const SimulateInputs& in) {
  // Written by hand rather than through toml++'s formatter so that sections and keys keep the
  // table's order and numbers their shortest round-trip form.
  auto real = [](double v) {
    std::string text = ShortestNumber(v);
    if (text.find_first_of(".eEn") == std::string::npos) text += ".0";  // stays a TOML float
    return text;
  };
  auto quoted = [](const std::string& v) {
    std::string text = "\"";
    for (char c : v) {
      if (c == '"' || c == '\\') text += '\\';
      text += c;
    }
    return text + "\"";
  };
  std::ostringstream s;
  s << "# Resolved pelletcal simulate configuration (SI units)\n";
  std::string section;
  for (const KeyDef& d : KeyTable()) {
    if (!Reported(d, in)) continue;
    if (in.calibration_given && SetByCalibration(d)) continue;  // [calibration] sets them on reload
    if (d.section != section) {
      section = d.section;
      s << "\n[" << section << "]\n";
    }
    s << d.Canonical() << " = ";
    switch (d.kind) {
      case Kind::kReal: s << real(d.Real(in)); break;
      case Kind::kInteger: s << d.get_int(in); break;
      case Kind::kChoice: s << quoted(d.get_choice(in)); break;
      case Kind::kBool: s << (d.flag(const_cast<SimulateInputs&>(in)) ? "true" : "false"); break;
    }
    s << "\n";
  }
  return s.str();
}

std::vector<std::string> SimulateConfigKeys() {
  std::vector<std::string> keys;
  for (const KeyDef& d : KeyTable())
    for (const UnitVariant& v : Variants(d.dim)) keys.push_back(d.section + "." + d.stem + v.suffix);
  return keys;
}

std::string MetricReportKey(const core::MetricInfo& info) {
  std::string key(info.name);
  if (info.report_unit != "-") key += "_" + std::string(info.report_unit);
  return key;
}

std::string MetricSiKey(const core::MetricInfo& info) {
  std::string key(info.name);
  if (info.report_unit == "mJ") key += "_J";
  else if (info.report_unit == "mm") key += "_m";
  else if (info.report_unit != "-") key += "_" + std::string(info.report_unit);
  return key;
}

nlohmann::json TpaAnalysisToJson(const core::TpaAnalysis& analysis) {
  nlohmann::json j = nlohmann::json::object();
  j["ok"] = analysis.ok;
  j["message"] = analysis.message;
  for (const core::MetricInfo& info : core::TpaMetricTable()) {
    const double v = analysis.metrics.*info.field;
    if (std::isfinite(v)) j[MetricReportKey(info)] = v * info.report_scale;
    else j[MetricReportKey(info)] = nullptr;
  }
  return j;
}

std::string AreaConventionName(core::AreaConvention convention) {
  return convention == core::AreaConvention::kDownstrokeOnly ? "downstroke" : "down-up";
}

std::string TriggerPositionName(core::TriggerPosition position) {
  return position == core::TriggerPosition::kSample ? "sample" : "interpolated";
}

core::TriggerPosition ParseTriggerPosition(const std::string& text, const std::string& what) {
  if (text == "interpolated") return core::TriggerPosition::kInterpolated;
  if (text == "sample") return core::TriggerPosition::kSample;
  throw UserError(what + " = \"" + text + "\" is not a trigger position (interpolated or sample)");
}

core::AreaConvention ParseAreaConvention(const std::string& text, const std::string& what) {
  if (text == "down-up") return core::AreaConvention::kDownAndUp;
  if (text == "downstroke") return core::AreaConvention::kDownstrokeOnly;
  throw UserError(what + " = '" + text + "' must be 'down-up' (Bourne: down- and upstroke) or 'downstroke'");
}

}  // namespace pelletcal::cli
