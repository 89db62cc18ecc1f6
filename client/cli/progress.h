// Progress of a remote job for people and for logs (weft submit --follow, weft watch).
//
// kBar (stderr is a terminal): one line redrawn in place,
//   "[#########...........]  45 %  1.18e+06/2.62e+06 photons  err 2.31 %  ETA 12 s  running  3/8 tasks"
// kLines (stderr is not a terminal): plain lines: one when the stage changes, at most one per
// `min_interval` when the tasks done change, one per 10 intervals when only the photons traced
// move (long tasks); heartbeats print nothing,
//   "jobs/ab12 running 45 % photons 1180000/2620000 err 2.31 % eta 12 s tasks 3/8"
// kQuiet: nothing. Output goes to stderr so stdout keeps the result (and --json stays parseable).
// Not thread safe: one printer per watch.
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

#include "weft/v1/service.pb.h"

namespace weft::cli {

class ProgressPrinter {
 public:
  enum class Mode { kBar, kLines, kQuiet };
  // kBar if `stream` is a terminal, else kLines.
  static Mode DefaultMode(std::FILE* stream = stderr);

  explicit ProgressPrinter(Mode mode, std::FILE* out = stderr,
                           std::chrono::milliseconds min_interval = std::chrono::milliseconds(1000));
  ~ProgressPrinter() { Finish(); }
  void Update(const v1::Job& job);
  // Ends a bar line (newline); idempotent.
  void Finish();

  static std::string Line(const v1::Job& job);
  static std::string Bar(const v1::Job& job, int width = 24);

 private:
  Mode mode_;
  std::FILE* out_;
  std::chrono::milliseconds min_interval_;
  std::chrono::steady_clock::time_point last_print_{};
  int last_stage_ = -1, last_state_ = -1, last_tasks_ = -1;
  uint64_t last_photons_ = 0;
  bool bar_open_ = false;
};

}  // namespace weft::cli
