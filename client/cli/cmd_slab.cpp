// `weft slab`: the slab validation tool (issue 3, "Validation geometry: the slab"). Runs the
// photon tracer on a plane-parallel slab lit from above and prints where the power goes.
// Unit-free: coefficients in 1/length, thickness in the same length. --theta is in degrees.
#include <cmath>
#include <iostream>
#include <string>

#include "client/cli/command.h"
#include "core/base/math.h"
#include "core/transport/slab_experiment.h"

namespace weft::cli {
namespace {

constexpr const char* kName = "slab";

int RunSlabCommand(const Args& args) {
  if (!args.positional.empty()) {
    return BadInput(kName, "unexpected argument '" + args.positional[0] + "'");
  }
  SlabSpec spec;
  const std::pair<const char*, double*> reals[] = {
      {"n", &spec.n},     {"n-above", &spec.n_above}, {"n-below", &spec.n_below},
      {"mua", &spec.mua}, {"mus", &spec.mus},         {"g", &spec.g}};
  for (const auto& [flag, dst] : reals) {
    const auto v = args.GetDouble(flag);
    if (!v) return kExitBadInput;
    *dst = *v;
  }
  const std::string thickness = args.Get("thickness");
  if (thickness == "inf" || thickness == "infinity") {
    spec.thickness = INFINITY;
  } else {
    const auto v = args.GetDouble("thickness");
    if (!v) return kExitBadInput;
    if (std::isinf(*v)) return BadInput(kName, "--thickness: write 'inf' for a semi-infinite slab");
    spec.thickness = *v;
  }
  const auto theta = args.GetDouble("theta");
  if (!theta) return kExitBadInput;
  if (!(*theta >= 0 && *theta < 90)) {
    return BadInput(kName, "--theta: must be in [0, 90) degrees, got " + args.Get("theta"));
  }
  spec.theta = *theta * kPi / 180.0;
  const std::string incidence = args.Get("incidence");
  if (incidence == "collimated") {
    spec.incidence = Incidence::kCollimated;
  } else if (incidence == "diffuse") {
    spec.incidence = Incidence::kDiffuse;
    if (args.Has("theta") && *theta != 0) {
      return BadInput(kName, "--theta: not used with --incidence diffuse");
    }
  } else {
    return BadInput(kName,
                    "--incidence: must be 'collimated' or 'diffuse', got '" + incidence + "'");
  }
  const std::string mode = args.Get("mode");
  if (mode == "analog") {
    spec.transport.mode = TransportMode::kAnalog;
  } else if (mode == "weighted") {
    spec.transport.mode = TransportMode::kWeighted;
  } else {
    return BadInput(kName, "--mode: must be 'analog' or 'weighted', got '" + mode + "'");
  }
  const auto photons = args.GetInt("photons");
  const auto seed = photons ? args.GetInt("seed") : std::nullopt;
  const auto threads = seed ? args.GetInt("threads") : std::nullopt;
  const auto batch = threads ? args.GetInt("batch") : std::nullopt;
  if (!batch) return kExitBadInput;
  if (*photons < 1) return BadInput(kName, "--photons: must be >= 1, got " + args.Get("photons"));
  if (*seed < 0) return BadInput(kName, "--seed: must be >= 0, got " + args.Get("seed"));
  if (*threads < 1 || *threads > 1024) {
    return BadInput(kName, "--threads: must be in [1, 1024], got " + args.Get("threads"));
  }
  if (*batch < 1) return BadInput(kName, "--batch: must be >= 1, got " + args.Get("batch"));
  spec.photons = static_cast<uint64_t>(*photons);
  spec.seed = static_cast<uint64_t>(*seed);
  spec.threads = static_cast<int>(*threads);
  spec.batch_size = static_cast<uint64_t>(*batch);
  if (args.Has("max-order")) {
    const auto order = args.GetInt("max-order");
    if (!order) return kExitBadInput;
    if (*order < 0) return BadInput(kName, "--max-order: must be >= 0");
    spec.transport.max_scatterings = static_cast<int>(*order);
  }

  if (Status st = spec.Validate(); !st.ok()) {
    // Field names in the spec are the flag names.
    return BadInput(kName, "--" + st.message());
  }
  StatusOr<SlabResult> result = RunSlab(spec);
  if (!result.ok()) {
    std::cerr << "weft " << kName << ": " << result.status().ToString() << "\n";
    return kExitFailed;
  }
  if (args.Has("json")) {
    std::cout << result->ToJson() << "\n";
  } else {
    std::cout << "slab: n " << spec.n << " (above " << spec.n_above << ", below " << spec.n_below
              << "), mua " << spec.mua << ", mus " << spec.mus << ", g " << spec.g
              << ", thickness " << spec.thickness << ", " << incidence << " incidence"
              << (spec.incidence == Incidence::kCollimated
                      ? " at " + args.Get("theta") + " deg" : std::string())
              << ", " << mode << " mode\n"
              << result->ToString();
  }
  return kExitOk;
}

Command MakeSlabCommand() {
  Command c;
  c.name = kName;
  c.summary = "photon transport in a plane-parallel slab (validation against published values)";
  c.usage =
      "weft slab [--n N] [--n-above N] [--n-below N] --mua A --mus S [--g G] [--thickness D|inf]\n"
      "          [--theta DEG | --incidence diffuse] [--photons P] [--mode analog|weighted]\n"
      "          [--seed S] [--threads T] [--json]";
  c.flags = {
      {"n", true, "refractive index of the slab", "1"},
      {"n-above", true, "refractive index above the slab (the light's side)", "1"},
      {"n-below", true, "refractive index below the slab", "1"},
      {"mua", true, "absorption coefficient, 1/length", "0"},
      {"mus", true, "scattering coefficient, 1/length", "0"},
      {"g", true, "Henyey-Greenstein asymmetry, in (-1, 1)", "0"},
      {"thickness", true, "slab thickness in the coefficients' length unit, or inf", "1"},
      {"theta", true, "polar angle of the collimated beam, degrees in [0, 90)", "0"},
      {"incidence", true, "collimated or diffuse (Lambertian)", "collimated"},
      {"photons", true, "number of photons", "1000000"},
      {"mode", true, "analog (absorb with P = mua/mut) or weighted (roulette)", "weighted"},
      {"seed", true, "random seed; same seed, same bits for any --threads", "1"},
      {"threads", true, "worker threads", "1"},
      {"batch", true, "photons per batch (part of the random stream's key)", "16384"},
      {"max-order", true, "stop photons at their (K+1)-th scattering (1 = single scattering)", ""},
      {"json", false, "print one JSON object instead of a table", ""},
  };
  c.run = RunSlabCommand;
  return c;
}

}  // namespace
}  // namespace weft::cli

WEFT_CLI_COMMAND(weft::cli::MakeSlabCommand);
