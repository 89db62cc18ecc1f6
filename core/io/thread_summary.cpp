#include "core/io/thread_summary.h"

#include <cmath>
#include <sstream>

#include "core/io/json_text.h"

namespace weft {

std::string JsonNumberOrNull(double v) { return std::isfinite(v) ? json_text::Number(v) : "null"; }

std::string ThreadSummaryJson(const thread::ThreadJob& job, const thread::ThreadResult& r,
                              const std::vector<JsonField>& header, const std::vector<JsonField>& run) {
  std::ostringstream s;
  s << "{\n  \"format\": \"weft-thread-summary\",\n  \"version\": 1,\n";
  s << "  \"convention\": \"beam-normalised, thread frame x=tangent z=normal\",\n";
  for (const auto& [name, value] : header) s << "  \"" << name << "\": " << value << ",\n";
  s << "  \"estimator\": \"" << thread::EstimatorName(job.estimator) << "\",\n";
  s << "  \"spectral_sampling\": \"" << (job.spectral == thread::SpectralMode::kShared ? "shared" : "independent")
    << "\",\n";
  s << "  \"photons\": " << r.photons_launched << ",\n";
  for (const auto& [name, value] : run) s << "  \"" << name << "\": " << value << ",\n";
  s << "  \"energy_weighted_rel_error\": {\"volume\": " << JsonNumberOrNull(r.volume_error) << ", \"total\": "
    << JsonNumberOrNull(r.total_error) << "},\n";
  const auto& c = r.counters;
  s << "  \"counters\": {\"photons_traced\": " << c.photons << ", \"collisions\": " << c.collisions
    << ", \"collisions_after_first\": " << c.collisions_after_first << ", \"wall_hits\": " << c.wall_hits
    << ", \"exits\": " << c.exits << ", \"roulette_kills\": " << c.roulette_kills
    << ", \"step_limit\": " << c.step_limit << ", \"max_order\": " << c.max_order << "},\n";
  s << "  \"wavelengths_nm\": " << json_text::DoubleArray(r.wavelengths_nm) << ",\n";
  s << "  \"fractions\": [";
  const size_t K = r.bands();
  for (int a = 0; a < (r.fractions.empty() ? 0 : r.alpha_bins); ++a) {
    const auto& f0 = r.fractions[a * K];
    s << (a ? "," : "") << "\n    {\"alpha_deg\": [" << JsonNumberOrNull(f0.alpha_lo_deg) << ", " << JsonNumberOrNull(f0.alpha_hi_deg)
      << "], \"photons\": " << f0.photons << ", \"bands\": [";
    for (size_t k = 0; k < K; ++k) {
      const auto& f = r.fractions[a * K + k];
      s << (k ? "," : "") << "\n      {\"wavelength_nm\": " << JsonNumberOrNull(f.wavelength_nm)
        << ", \"reflected\": " << JsonNumberOrNull(f.reflected) << ", \"reflected_se\": " << JsonNumberOrNull(f.reflected_se)
        << ", \"reflected_specular\": " << JsonNumberOrNull(f.reflected_specular)
        << ", \"reflected_specular_se\": " << JsonNumberOrNull(f.reflected_specular_se)
        << ", \"transmitted\": " << JsonNumberOrNull(f.transmitted) << ", \"transmitted_se\": " << JsonNumberOrNull(f.transmitted_se)
        << ", \"absorbed\": " << JsonNumberOrNull(f.absorbed) << ", \"absorbed_se\": " << JsonNumberOrNull(f.absorbed_se)
        << ", \"absorbed_tallied\": " << JsonNumberOrNull(f.absorbed_tallied)
        << ", \"absorbed_tallied_se\": " << JsonNumberOrNull(f.absorbed_tallied_se) << "}";
    }
    s << "]}";
  }
  s << "\n  ]";
  // effects.rgb (docs/effects.md): the channels' band weights and R / T / A per channel.
  if (r.rgb && job.effects.rgb) {
    const auto& w = *job.effects.rgb;
    s << ",\n  \"rgb\": {\"channels\": [\"" << r.rgb->names[0] << "\", \"" << r.rgb->names[1] << "\", \""
      << r.rgb->names[2] << "\"], \"weights\": [";
    for (size_t j = 0; j < 3; ++j) {
      std::vector<double> row(w.weights.begin() + j * w.bands, w.weights.begin() + (j + 1) * w.bands);
      s << (j ? ", " : "") << json_text::DoubleArray(row);
    }
    s << "], \"fractions\": [";
    for (size_t i = 0; i < r.rgb->fractions.size(); ++i) {
      const auto& f = r.rgb->fractions[i];
      if (i % 3 == 0)
        s << (i ? "]}," : "") << "\n    {\"alpha_deg\": [" << JsonNumberOrNull(f.alpha_lo_deg) << ", "
          << JsonNumberOrNull(f.alpha_hi_deg) << "], \"channels\": [";
      s << (i % 3 ? ", " : "") << "{\"name\": \"" << r.rgb->names[i % 3] << "\", \"reflected\": " << JsonNumberOrNull(f.reflected)
        << ", \"reflected_se\": " << JsonNumberOrNull(f.reflected_se) << ", \"transmitted\": " << JsonNumberOrNull(f.transmitted)
        << ", \"transmitted_se\": " << JsonNumberOrNull(f.transmitted_se) << ", \"absorbed\": " << JsonNumberOrNull(f.absorbed)
        << ", \"absorbed_se\": " << JsonNumberOrNull(f.absorbed_se) << "}";
    }
    s << (r.rgb->fractions.empty() ? "" : "]}") << "\n  ]}";
  }
  s << "\n}\n";
  return s.str();
}

}  // namespace weft
