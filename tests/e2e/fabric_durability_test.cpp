// End-to-end durability of fabric jobs: SIGKILL while the fabric Monte Carlo runs, restart with
// another worker count; the result is the same bytes as an uninterrupted run.
#include <sys/wait.h>

#include "tests/e2e/fabric_spec.h"

namespace weft::e2e {
namespace {

using weft::v1::Job;

// SIGKILL while the fabric Monte Carlo runs, restart: the same bytes as an uninterrupted run.
TEST(FabricDurability, SigkillMidFabricJobThenRestartGivesTheUninterruptedResult) {
  TempDir dir;
  const auto spec = FabricSpec(4000, 4000, 21);  // 36 incident cells, one per task: 36 tasks
  std::string reference;
  {
    Weftd ref(dir.path() + "/ref", {"--workers", "2", "--photons-per-task", std::to_string(kPerTask)});
    const Job j = WatchToEnd(ref.stub(), Submit(ref.stub(), spec).name(), 300).back().job();
    ASSERT_EQ(j.state(), Job::SUCCEEDED) << j.error();
    std::string d;
    reference = ReadBlob(ref.stub(), ByName(j.name(), weft::v1::EXR), &d);
  }
  const std::string data = dir.path() + "/data";
  std::string name;
  {
    Weftd a(data, {"--workers", "2", "--photons-per-task", std::to_string(kPerTask)});
    name = Submit(a.stub(), spec).name();
    // Kill once some, not all, fabric tasks are done.
    const bool mid = PollUntil(
        [&] {
          const Job j = GetJob(a.stub(), name);
          return j.state() == Job::RUNNING && j.progress().tasks_done() >= 3;
        },
        std::chrono::seconds(240));
    ASSERT_TRUE(mid);
    const Job before = GetJob(a.stub(), name);
    ASSERT_LT(before.progress().tasks_done(), before.progress().tasks_total());
    const int status = a.Kill(SIGKILL);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
  }
  Weftd b(data, {"--workers", "1", "--photons-per-task", std::to_string(kPerTask)});
  const Job j = WatchToEnd(b.stub(), name, 300).back().job();
  ASSERT_EQ(j.state(), Job::SUCCEEDED) << j.error();
  std::string d;
  const std::string resumed = ReadBlob(b.stub(), ByName(name, weft::v1::EXR), &d);
  EXPECT_TRUE(resumed == reference) << "the resumed fabric result differs from the uninterrupted one";
}

}  // namespace
}  // namespace weft::e2e
