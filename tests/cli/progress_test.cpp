// ProgressPrinter: the bar and line formats, and which events print in line mode (stage changes,
// throttled task counts, heartbeats silent, the terminal state always).
#include "client/cli/progress.h"

#include <cstdio>
#include <string>

#include <gtest/gtest.h>

namespace weft::cli {
namespace {

v1::Job MakeJob(v1::Job::State state, v1::Progress::Stage stage, uint64_t traced, int tasks_done) {
  v1::Job j;
  j.set_name("jobs/abc");
  j.set_state(state);
  auto* p = j.mutable_progress();
  p->set_stage(stage);
  p->set_photons_traced(traced);
  p->set_photons_planned(1000);
  p->set_tasks_done(tasks_done);
  p->set_tasks_total(4);
  p->set_error_estimate(0.0231);
  p->set_eta_s(12);
  return j;
}

std::string Captured(std::FILE* f) {
  std::fflush(f);
  std::rewind(f);
  std::string s;
  char buf[512];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) s.append(buf, n);
  return s;
}

TEST(Progress, Formats) {
  const auto j = MakeJob(v1::Job::RUNNING, v1::Progress::RUNNING, 500, 2);
  EXPECT_EQ(ProgressPrinter::Line(j), "jobs/abc running 50 % photons 500/1000 err 2.31 % eta 12 s tasks 2/4");
  const std::string bar = ProgressPrinter::Bar(j, 10);
  EXPECT_EQ(bar.substr(0, 12), "[#####.....]") << bar;
  EXPECT_NE(bar.find("ETA 12 s"), std::string::npos) << bar;
  EXPECT_NE(bar.find("2/4 tasks"), std::string::npos) << bar;
  EXPECT_NE(ProgressPrinter::Line(MakeJob(v1::Job::SUCCEEDED, v1::Progress::DONE, 1000, 4)).find("done 100 %"),
            std::string::npos);
}

TEST(Progress, LineModePrintsChangesNotHeartbeats) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    // A long interval: only stage changes and the end may print.
    ProgressPrinter p(ProgressPrinter::Mode::kLines, f, std::chrono::hours(1));
    p.Update(MakeJob(v1::Job::QUEUED, v1::Progress::QUEUED, 0, 0));     // first: prints
    p.Update(MakeJob(v1::Job::QUEUED, v1::Progress::QUEUED, 0, 0));     // heartbeat: silent
    p.Update(MakeJob(v1::Job::RUNNING, v1::Progress::RUNNING, 100, 0)); // stage change: prints
    p.Update(MakeJob(v1::Job::RUNNING, v1::Progress::RUNNING, 300, 1)); // task moved, throttled
    p.Update(MakeJob(v1::Job::RUNNING, v1::Progress::RUNNING, 400, 1)); // photons only: silent
    p.Update(MakeJob(v1::Job::SUCCEEDED, v1::Progress::DONE, 1000, 4)); // terminal: prints
  }
  const std::string out = Captured(f);
  std::fclose(f);
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 3) << out;
  EXPECT_EQ(out.find('\r'), std::string::npos);
  EXPECT_NE(out.find("queued"), std::string::npos);
  EXPECT_NE(out.find("tasks 4/4"), std::string::npos);
}

TEST(Progress, BarModeRedrawsOneLine) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    ProgressPrinter p(ProgressPrinter::Mode::kBar, f);
    p.Update(MakeJob(v1::Job::RUNNING, v1::Progress::RUNNING, 100, 0));
    p.Update(MakeJob(v1::Job::RUNNING, v1::Progress::RUNNING, 200, 1));
  }
  const std::string out = Captured(f);
  std::fclose(f);
  EXPECT_EQ(std::count(out.begin(), out.end(), '\r'), 2) << out;
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;  // Finish ends the line
}

}  // namespace
}  // namespace weft::cli
