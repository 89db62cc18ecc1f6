// What the tracer needs to know about the medium, and how to run it.
//
// TransportMedium: a homogeneous medium, coefficients in 1/length (1/um in core). The phase
// function is borrowed, not owned: it must outlive every trace that uses it (PhaseFunction is
// immutable, so one instance may be shared by all worker threads).
//
// TransportMode:
//  kAnalog   the source's algorithm: at an interaction the photon is absorbed with probability
//            sigma_a / sigma_t (ending it) or scatters; weights stay 1; Fresnel is a coin flip.
//  kWeighted implicit capture: at every interaction weight *= albedo (the lost part is tallied as
//            absorbed where it happens), the photon always scatters; when the weight drops below
//            roulette_threshold it survives with probability 1 / roulette_boost with its weight
//            multiplied by roulette_boost, or ends. E[weight after] = weight: unbiased. Fresnel is
//            a coin flip inside the medium; at entry the specular part is split off
//            deterministically (weight (1 - R) enters).
#pragma once

#include <cstdint>
#include <limits>
#include <string>

#include "core/base/status.h"
#include "core/medium/phase.h"

namespace weft {

struct TransportMedium {
  double sigma_s = 0;                  // scattering coefficient, 1/length, >= 0
  double sigma_a = 0;                  // absorption coefficient, 1/length, >= 0
  const PhaseFunction* phase = nullptr;  // required if sigma_s > 0; not owned

  double sigma_t() const { return sigma_s + sigma_a; }
  double albedo() const { return sigma_t() > 0 ? sigma_s / sigma_t() : 0.0; }
  Status Validate(const std::string& field_prefix = "medium") const;
  std::string ToString() const;
};

enum class TransportMode : uint8_t { kAnalog, kWeighted };
const char* TransportModeName(TransportMode mode);

struct TransportOptions {
  TransportMode mode = TransportMode::kWeighted;
  double roulette_threshold = 1e-4;  // weighted mode: play roulette below this weight
  double roulette_boost = 10.0;      // survivors' weight factor (= 1 / survival probability)
  // Scattering order limit: a photon that would scatter for the (max_scatterings + 1)-th time
  // ends there (Fate::kScatterCap; its weight goes to the sink's OnDiscard). 1 = single
  // scattering only: exits of photons scattered once are tallied, higher orders are not.
  int max_scatterings = std::numeric_limits<int>::max();
  // Hard cap on loop iterations (interactions + boundary hits) per photon. Hitting it is a
  // rare event, counted (TransportCounters::step_cap_hits) and reported by every tool.
  int64_t max_steps = 100'000'000;

  Status Validate(const std::string& field_prefix = "options") const;
};

}  // namespace weft
