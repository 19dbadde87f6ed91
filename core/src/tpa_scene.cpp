#include "pelletcal/core/tpa_scene.h"

#include <cstddef>
#include <utility>

#include "tpa_setup.h"

namespace pelletcal::core {

struct TpaScene::State {
  dem::DemWorld world;
  dem::PlateProfile profile;
  dem::PlateState plates;
};

TpaScene::TpaScene(std::unique_ptr<State> state) : state_(std::move(state)) {}
TpaScene::TpaScene(const TpaScene& other) : state_(std::make_unique<State>(*other.state_)) {}
TpaScene& TpaScene::operator=(const TpaScene& other) {
  if (this != &other) state_ = std::make_unique<State>(*other.state_);
  return *this;
}
TpaScene::~TpaScene() = default;

std::unique_ptr<TpaScene> TpaScene::Build(const SimulationConfig& config, std::string* error) {
  dem::TpaSetup setup;
  if (!dem::BuildTpaSetup(config, &setup, error)) return nullptr;
  return std::unique_ptr<TpaScene>(
      new TpaScene(std::make_unique<State>(State{std::move(*setup.world), setup.profile, setup.plates})));
}

void TpaScene::Step() {
  State& s = *state_;
  double z = 0.0, vz = 0.0;
  s.profile.At(s.world.time_s() + s.world.params().time_step_s, &z, &vz);
  s.plates.top_z_m = z;
  s.plates.top_vz_m_s = vz;
  s.world.Step(s.plates);
}

double TpaScene::time_s() const { return state_->world.time_s(); }
double TpaScene::time_step_s() const { return state_->world.params().time_step_s; }
int TpaScene::particles() const { return std::as_const(state_->world).particles().size(); }
int TpaScene::intact_bonds() const { return state_->world.bonds().size(); }
int TpaScene::listed_contacts() const { return state_->world.contacts().size(); }
int TpaScene::neighbor_builds() const { return state_->world.neighbor_builds(); }

int TpaScene::touching_contacts() const {
  const dem::ParticleArrays& p = std::as_const(state_->world).particles();
  const dem::ContactList& c = state_->world.contacts();
  int touching = 0;
  for (int k = 0; k < c.size(); ++k) {
    const int i = c.i[static_cast<std::size_t>(k)], j = c.j[static_cast<std::size_t>(k)];
    const double d = dem::Norm(p.Position(j) - p.Position(i));
    if (d < p.radius[static_cast<std::size_t>(i)] + p.radius[static_cast<std::size_t>(j)]) ++touching;
  }
  return touching;
}

}  // namespace pelletcal::core
