#include "client/cli/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace weft::cli {
namespace {

std::string StageName(const v1::Job& j) {
  if (j.state() == v1::Job::SUCCEEDED) return "done";
  if (j.state() == v1::Job::FAILED) return "failed";
  if (j.state() == v1::Job::CANCELLED) return "cancelled";
  switch (j.progress().stage()) {
    case v1::Progress::CACHE_CHECK: return "cache check";
    case v1::Progress::QUEUED: return "queued";
    case v1::Progress::RUNNING: return "running";
    case v1::Progress::DONE: return "done";
    default: return "starting";
  }
}

double Fraction(const v1::Job& j) {
  const auto& p = j.progress();
  if (j.state() == v1::Job::SUCCEEDED) return 1.0;
  if (p.photons_planned() > 0) return std::clamp(double(p.photons_traced()) / double(p.photons_planned()), 0.0, 1.0);
  if (p.tasks_total() > 0) return std::clamp(double(p.tasks_done()) / p.tasks_total(), 0.0, 1.0);
  return 0.0;
}

std::string Eta(double s) {
  char b[32];
  if (!(s > 0) || !std::isfinite(s)) return "--";
  if (s < 90) std::snprintf(b, sizeof b, "%.0f s", s);
  else if (s < 5400) std::snprintf(b, sizeof b, "%.0f min", s / 60);
  else std::snprintf(b, sizeof b, "%.1f h", s / 3600);
  return b;
}

std::string Err(double e) {
  if (!(e > 0)) return "--";
  char b[32];
  std::snprintf(b, sizeof b, "%.3g %%", 100 * e);
  return b;
}

}  // namespace

ProgressPrinter::Mode ProgressPrinter::DefaultMode(std::FILE* stream) {
  return isatty(fileno(stream)) ? Mode::kBar : Mode::kLines;
}

ProgressPrinter::ProgressPrinter(Mode mode, std::FILE* out, std::chrono::milliseconds min_interval)
    : mode_(mode), out_(out), min_interval_(min_interval) {}

std::string ProgressPrinter::Line(const v1::Job& j) {
  const auto& p = j.progress();
  char b[512];
  std::snprintf(b, sizeof b, "%s %s %.0f %% photons %llu/%llu err %s eta %s tasks %d/%d", j.name().c_str(),
                StageName(j).c_str(), 100 * Fraction(j), static_cast<unsigned long long>(p.photons_traced()),
                static_cast<unsigned long long>(p.photons_planned()), Err(p.error_estimate()).c_str(),
                Eta(p.eta_s()).c_str(), p.tasks_done(), p.tasks_total());
  return b;
}

std::string ProgressPrinter::Bar(const v1::Job& j, int width) {
  const auto& p = j.progress();
  const double f = Fraction(j);
  const int full = static_cast<int>(std::floor(f * width + 1e-9));
  std::string bar = "[" + std::string(full, '#') + std::string(width - full, '.') + "]";
  char b[512];
  std::snprintf(b, sizeof b, "%s %3.0f %%  %.3g/%.3g photons  err %s  ETA %s  %s  %d/%d tasks", bar.c_str(), 100 * f,
                double(p.photons_traced()), double(p.photons_planned()), Err(p.error_estimate()).c_str(),
                Eta(p.eta_s()).c_str(), StageName(j).c_str(), p.tasks_done(), p.tasks_total());
  return b;
}

void ProgressPrinter::Update(const v1::Job& j) {
  if (mode_ == Mode::kQuiet) return;
  const auto now = std::chrono::steady_clock::now();
  if (mode_ == Mode::kBar) {
    // \r then clear to the end of the line.
    std::fprintf(out_, "\r%s\x1b[K", Bar(j).c_str());
    std::fflush(out_);
    bar_open_ = true;
    return;
  }
  const bool terminal = j.state() == v1::Job::SUCCEEDED || j.state() == v1::Job::FAILED ||
                        j.state() == v1::Job::CANCELLED;
  const bool stage_changed = j.progress().stage() != last_stage_ || j.state() != last_state_;
  const bool tasks_changed = j.progress().tasks_done() != last_tasks_;
  const bool photons_moved = j.progress().photons_traced() != last_photons_;
  // Heartbeats and unchanged snapshots print nothing; photons moving inside a long task print
  // every 10 intervals; task counts at most once per interval.
  if (!stage_changed && !tasks_changed && !(photons_moved && now - last_print_ >= 10 * min_interval_)) return;
  if (!stage_changed && !terminal && now - last_print_ < min_interval_) return;  // throttle
  last_photons_ = j.progress().photons_traced();
  last_stage_ = j.progress().stage();
  last_state_ = j.state();
  last_tasks_ = j.progress().tasks_done();
  last_print_ = now;
  std::fprintf(out_, "%s\n", Line(j).c_str());
  std::fflush(out_);
}

void ProgressPrinter::Finish() {
  if (bar_open_) std::fprintf(out_, "\n"), std::fflush(out_);
  bar_open_ = false;
}

}  // namespace weft::cli
