// `weft estimate SPEC.json --target 2%`: what a target error costs (issue 7, docs/accuracy.md).
// In-process by default: prepare the job, run a short pilot of it (core/accuracy/pilot.h) on
// --threads threads, fit error = C / sqrt(N) and time = a + b N, and print the photon budget and the
// wall time that reach the target on those threads. With --server, weftd runs the pilot and
// predicts for its own workers and task size (the Estimate RPC). Thread jobs only.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "client/cli/remote.h"
#include "core/accuracy/pilot.h"
#include "core/io/json_text.h"
#include "proto/convert/estimate_convert.h"
#include "proto/convert/fabric_convert.h"
#include "proto/convert/thread_convert.h"

namespace weft::cli {
namespace {

constexpr const char* kName = "estimate";

// "2%" -> 0.02, "0.02" -> 0.02; nullopt after printing why (exit 2).
std::optional<double> ParseTarget(const std::string& text) {
  if (text.empty()) {
    BadInput(kName, "--target: required, e.g. --target 2% or --target 0.02");
    return std::nullopt;
  }
  std::string s = text;
  const bool percent = s.back() == '%';
  if (percent) s.pop_back();
  char* end = nullptr;
  const double v = s.empty() ? NAN : std::strtod(s.c_str(), &end);
  if (s.empty() || end == s.c_str() || *end != '\0' || !std::isfinite(v)) {
    BadInput(kName, "--target: '" + text + "' is not a number or a percentage (e.g. 2% or 0.02)");
    return std::nullopt;
  }
  const double f = percent ? v / 100 : v;
  if (!(f > 0 && f <= 1)) {
    BadInput(kName, "--target: must be in (0, 1] as a fraction or in (0 %, 100 %], got " + text +
                        (!percent && v > 1 ? " (did you mean " + text + "%?)" : ""));
    return std::nullopt;
  }
  return f;
}

std::string Duration(double s) {
  char b[64];
  if (s < 120) std::snprintf(b, sizeof b, "%.1f s", s);
  else if (s < 7200) std::snprintf(b, sizeof b, "%.0f s (%.1f min)", s, s / 60);
  else if (s < 3 * 86400) std::snprintf(b, sizeof b, "%.0f s (%.1f h)", s, s / 3600);
  else std::snprintf(b, sizeof b, "%.3g s (%.1f days)", s, s / 86400);
  return b;
}

bool PreAsymptotic(const v1::EstimateResponse& e) {
  accuracy::CostModel m;
  m.fitted_exponent = e.fitted_exponent();
  return m.PreAsymptotic();
}

int Print(const v1::EstimateResponse& e, bool json, const std::string& where) {
  if (json) {
    using json_text::Number;
    std::cout << "{\"target_error\": " << Number(e.target_error()) << ", \"photons\": " << e.photons()
              << ", \"seconds\": " << Number(e.seconds()) << ", \"photons_upper\": " << e.photons_upper()
              << ", \"seconds_upper\": " << Number(e.seconds_upper()) << ", \"workers\": " << e.workers()
              << ", \"where\": " << json_text::Quote(where) << ",\n \"model\": {\"error_constant\": "
              << Number(e.error_constant()) << ", \"seconds_per_photon\": " << Number(e.seconds_per_photon())
              << ", \"setup_s\": " << Number(e.setup_s()) << ", \"prepare_s\": " << Number(e.prepare_s())
              << ", \"photons_per_task\": " << e.photons_per_task() << "},\n \"pilot\": {\"photons\": "
              << e.pilot_photons() << ", \"seconds\": " << Number(e.pilot_seconds())
              << ", \"error\": " << Number(e.pilot_error()) << ", \"fitted_exponent\": "
              << Number(e.fitted_exponent()) << ", \"pre_asymptotic\": "
              << (PreAsymptotic(e) ? "true" : "false") << "}}\n";
    return kExitOk;
  }
  std::printf("pilot (%s): %llu photons in %.1f s, error %.2f %%  ->  error = %.4g / sqrt(photons)\n",
              where.c_str(), static_cast<unsigned long long>(e.pilot_photons()), e.pilot_seconds(),
              100 * e.pilot_error(), e.error_constant());
  std::printf("target %.3g %%: %llu photons, %s on %d %s (preparing %.1f s; %.3g s per photon per %s)\n",
              100 * e.target_error(), static_cast<unsigned long long>(e.photons()), Duration(e.seconds()).c_str(),
              e.workers(), where == "server" ? "worker(s)" : "thread(s)", e.prepare_s(),
              e.seconds_per_photon() * (where == "server" ? 1 : e.workers()),
              where == "server" ? "worker" : "thread");
  if (PreAsymptotic(e)) {
    std::printf("note: the pilot's error falls as photons^%.2f, not yet as 1/sqrt(photons) (few photons per cell):\n"
                "      the numbers above are lower bounds.",
                e.fitted_exponent());
    if (e.photons_upper() <= 100 * std::max<uint64_t>(1, e.photons()))
      std::printf(" Along the pilot's slope: %llu photons, %s (an upper estimate).\n",
                  static_cast<unsigned long long>(e.photons_upper()), Duration(e.seconds_upper()).c_str());
    else
      std::printf(" The pilot is too short to bound them from above.\n");
    std::printf("      A longer pilot (--pilot-seconds) or a coarser grid narrows the range.\n");
  }
  return kExitOk;
}

int Run(const Args& args) {
  if (args.positional.size() != 1)
    return BadInput(kName, "exactly one job file is required: weft estimate SPEC.json --target 2%");
  const auto target = ParseTarget(args.Get("target"));
  if (!target) return kExitBadInput;
  double pilot_seconds = 5;
  if (args.Has("pilot-seconds")) {
    const auto v = args.GetDouble("pilot-seconds");
    if (!v) return kExitBadInput;
    if (!(*v > 0 && *v <= 60))
      return BadInput(kName, "--pilot-seconds: must be in (0, 60], got " + args.Get("pilot-seconds"));
    pilot_seconds = *v;
  }
  const std::string spec_path = args.positional[0];
  std::ifstream in(spec_path);
  if (!in) return BadInput(kName, spec_path + ": cannot read the job file");
  std::stringstream buf;
  buf << in.rdbuf();
  if (convert::LooksLikeFabricJob(buf.str()))
    return BadInput(kName, spec_path + ": estimates are for thread jobs only (a fabric job's cost: bench/README.md)");
  auto spec = convert::ParseJobSpecJson(buf.str());
  if (!spec.ok()) return BadInput(kName, spec_path + ": " + spec.status().message());

  if (args.Has("server")) {
    auto client = MakeClient(kName, args);
    if (!client) return kExitBadInput;
    v1::EstimateRequest req;
    *req.mutable_spec() = *spec;
    req.set_target_error(*target);
    req.set_pilot_seconds(pilot_seconds);
    auto e = client->Estimate(req);
    if (!e.ok()) return ReportError(kName, e.status(), client->options().address);
    return Print(*e, args.Has("json"), "server");
  }

  int threads = 1, threads_exit = 0;
  if (!ThreadsFlag(args, kName, &threads, &threads_exit)) return threads_exit;
  accuracy::PilotOptions po;
  po.seconds = pilot_seconds;
  po.threads = threads;
  if (args.Has("pilot-photons")) {
    const auto n = args.GetInt("pilot-photons");
    if (!n) return kExitBadInput;
    if (*n < 64) return BadInput(kName, "--pilot-photons: must be >= 64, got " + args.Get("pilot-photons"));
    po.max_photons = static_cast<uint64_t>(*n);
  }
  const auto t0 = std::chrono::steady_clock::now();
  auto conv = convert::ThreadJobFromProto(*spec);
  if (!conv.ok()) return BadInput(kName, conv.status().message());
  const double prepare_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  auto pilot = accuracy::RunPilot(conv->job, po);
  if (!pilot.ok()) {
    if (pilot.status().code() == StatusCode::kInvalidArgument) return BadInput(kName, pilot.status().message());
    std::cerr << "weft estimate: " << pilot.status().ToString() << "\n";
    return kExitFailed;
  }
  const accuracy::Prediction p = accuracy::Predict(pilot->model, *target, threads);
  const v1::EstimateResponse e = convert::EstimateToProto(*pilot, p, *target, threads, prepare_s, 0);
  return Print(e, args.Has("json"), "local");
}

Command MakeEstimateCommand() {
  Command c;
  c.name = kName;
  c.summary = "predict the photons and wall time a thread job needs for a target error (short pilot run)";
  c.usage = "weft estimate SPEC.json --target 2% [--threads N] [--pilot-seconds S] [--pilot-photons N] [--json] "
            "[--server HOST:PORT]";
  c.flags = RemoteFlags({{"target", true, "target energy-weighted relative error: 2% or 0.02, in (0, 1]", ""},
                         {"threads", true, "local: threads of the pilot and of the predicted run", "all cores"},
                         {"pilot-seconds", true, "wall time of the pilot, in (0, 60] (at least 4 rounds)", "5"},
                         {"pilot-photons", true, "local: photon cap of the pilot, >= 64", "4194304"}});
  c.run = Run;
  return c;
}

}  // namespace

WEFT_CLI_COMMAND(MakeEstimateCommand);

}  // namespace weft::cli
