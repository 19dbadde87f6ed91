// Pellet (agglomerate) generation, docs/model.md §4.3. Two methods: carved (the default) grows
// a random packing in a periodic box and cuts the pellet out of it, so the solid fraction is
// the requested one at every sphere size; mould inserts the spheres at reduced radius inside
// a rigid frictionless cylindrical mould by random sequential addition, then grows them in
// stages, each relaxed until the overlaps vanish (it jams below phi ~ 0.55 in the 3.5 mm
// sample mould). Bonds are created afterwards by the
// engine. Everything random derives from PelletOptions::seed through the project's own
// xoshiro256** generator, so a seed gives the same packing on every platform.
//
// Relaxation is the zero-inertia limit of frictionless damped contact dynamics: the FIRE
// minimiser (Bitzek et al. 2006) of the harmonic overlap energy sum(d^2)/2 over pairs and
// mould walls. It reaches a force-free packing in a few hundred iterations per stage, where
// damped Hertz dynamics at the real stiffness would need ~10^4 steps of 0.2 us; the packing
// is a geometric object, so the contact law used to find it does not matter once the
// overlaps are below the tolerance (1e-6 R: a residual Hertz force of ~1e-7 N).
#pragma once

#include <string>
#include <vector>

#include "pelletcal/core/simulate.h"

namespace pelletcal::core::dem {

struct Packing {
  // Axial frame: cylinder axis along z, base at z = 0, axis through x = y = 0.
  std::vector<double> x, y, z, r;
  double solid_fraction = 0.0;        // sum of sphere volumes / cylinder volume
  double solid_fraction_core = 0.0;   // point-sampled at least one mean diameter from the walls
  double max_overlap_ratio = 0.0;     // largest pair or wall overlap / mean radius
  double rsa_radius_scale = 0.0;      // radius scale at which the spheres were inserted
  double radius_scale = 0.0;          // final radius / requested radius (< 1 if the mould jammed)
  double carve_measure = 0.0;         // carved packings: max(rho/(D/2), |z-H/2|/(H/2)) of the last sphere taken
  int growth_stages = 0;
  int growth_attempts = 0;            // carved: random starts tried (a start can jam near the densest packing)
  long relaxation_iterations = 0;
  bool ok = false;
  std::string message;
};

// Number of spheres for the options: particle_count if > 0, else the count that gives the
// target solid fraction, N = phi V / (4/3 pi R^3 (1 + s^2)) for radii uniform in
// [R(1 - s), R(1 + s)] (E[r^3] = R^3 (1 + s^2)).
int PelletParticleCount(const PelletOptions& options);

// The packing of options.packing: carved from a periodic random packing (the default) or
// grown inside the rigid mould.
Packing GeneratePacking(const PelletOptions& options);
// Growth inside the rigid mould; a narrow mould jams below the requested fraction.
Packing GenerateMouldPacking(const PelletOptions& options);

}  // namespace pelletcal::core::dem
