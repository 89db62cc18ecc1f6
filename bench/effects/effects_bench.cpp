// What simulating only the asked-for effects saves (issue 7; docs/effects.md): the cotton example
// (examples/cotton-thread.json, 33 bands, 10-degree grid) with each effect, conversion (Mie
// tables of the computed bands) and the thread job timed apart, one worker thread.
//   effects_bench --benchmark_repetitions=2 --benchmark_enable_random_interleaving=true
// Counters: bands computed, Mie solves, table tally records, photons traced, and the CPU
// seconds of the two stages.
#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <sstream>
#include <string>

#include <benchmark/benchmark.h>

#include "core/base/math.h"
#include "core/medium/medium.h"
#include "core/thread/estimators.h"
#include "proto/convert/thread_convert.h"

namespace {

std::string Example() {
  std::ifstream in(std::string(WEFT_SOURCE_DIR) + "/examples/cotton-thread.json");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The example with `effects` added as the last member.
std::string WithEffects(const std::string& effects) {
  std::string j = Example();
  if (effects.empty()) return j;
  const size_t end = j.rfind('}');
  return j.substr(0, end) + ", \"effects\": " + effects + "}\n";
}

const char* kVariants[][2] = {
    {"full", ""},
    {"no_transmission", R"({"transmission": false})"},
    {"rows_2", R"({"incident_directions": [{"theta_deg": 30, "phi_deg": 90}, {"theta_deg": 60, "phi_deg": 90}]})"},
    {"pairs_2", R"({"pairs": [{"wi": {"theta_deg": 30, "phi_deg": 90}, "wo": {"theta_deg": 30, "phi_deg": 270}},
                             {"wi": {"theta_deg": 60, "phi_deg": 90}, "wo": {"theta_deg": 10, "phi_deg": 270}}]})"},
    {"rgb_srgb", R"({"rgb": {"standard": "LINEAR_SRGB"}})"},
    {"rgb_narrow", R"({"rgb": {"red": {"wavelengths_nm": [590, 620, 650], "values": [0, 1, 0]},
                               "green": {"wavelengths_nm": [500, 530, 560], "values": [0, 1, 0]},
                               "blue": {"wavelengths_nm": [430, 455, 480], "values": [0, 1, 0]}}})"},
    {"bands_3", R"({"band_wavelengths_nm": [450, 550, 650]})"},
};

double CpuSeconds() {
  return static_cast<double>(std::clock()) / CLOCKS_PER_SEC;
}

void BM_Effect(benchmark::State& state) {
  const std::string json = WithEffects(kVariants[state.range(0)][1]);
  state.SetLabel(kVariants[state.range(0)][0]);
  double convert_s = 0, trace_s = 0, bands = 0, mie = 0, records = 0, photons = 0, cell_rel_se = 0;
  for (auto _ : state) {
    const double t0 = CpuSeconds();
    auto spec = weft::convert::ParseJobSpecJson(json);
    if (!spec.ok()) { state.SkipWithError(spec.status().ToString().c_str()); return; }
    spec->mutable_accuracy()->set_photons(20000);
    auto conv = weft::convert::ThreadJobFromProto(*spec);
    if (!conv.ok()) { state.SkipWithError(conv.status().ToString().c_str()); return; }
    const double t1 = CpuSeconds();
    conv->job.threads = 1;
    auto r = weft::thread::RunThreadJob(conv->job);
    if (!r.ok()) { state.SkipWithError(r.status().ToString().c_str()); return; }
    const double t2 = CpuSeconds();
    convert_s += t1 - t0;
    trace_s += t2 - t1;
    bands = static_cast<double>(conv->job.model.bands.size());
    mie = static_cast<double>(conv->optics.stats.mie_calls);
    records = 0;
    for (uint64_t n : r->cell_tallies) records += static_cast<double>(n);
    photons = static_cast<double>(r->counters.photons);
    // Relative standard error of the first pair's cell (wi 30/90, wo 30/270 degrees) in the band
    // nearest 550 nm: what the same photons buy where the scene looks.
    const auto& g = conv->job.grid;
    const int ib = weft::thread::internal::IncidentBin(g, weft::DirectionFromAngles(30.5 * weft::kPi / 180, 90.5 * weft::kPi / 180));
    const int ob = weft::thread::internal::OutgoingBin(g, weft::DirectionFromAngles(30.5 * weft::kPi / 180, 270.5 * weft::kPi / 180));
    size_t k = 0;
    for (size_t b = 0; b < r->bands(); ++b)
      if (std::abs(r->wavelengths_nm[b] - 550) < std::abs(r->wavelengths_nm[k] - 550)) k = b;
    const size_t i = (static_cast<size_t>(ib) * g.outgoing_bins() + static_cast<size_t>(ob)) * r->bands() + k;
    cell_rel_se = r->volume[i] > 0 ? r->volume_se[i] / r->volume[i] : 0.0;
  }
  state.counters["cell_rel_se"] = cell_rel_se;
  const double it = static_cast<double>(state.iterations());
  state.counters["convert_cpu_s"] = convert_s / it;
  state.counters["trace_cpu_s"] = trace_s / it;
  state.counters["bands"] = bands;
  state.counters["mie_solves"] = mie;
  state.counters["tally_records"] = records;
  state.counters["photons"] = photons;
}

BENCHMARK(BM_Effect)->DenseRange(0, 6)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace

BENCHMARK_MAIN();
