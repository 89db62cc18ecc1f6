// The weft CLI's remote commands as a user or a script sees them: exit codes, --json output,
// plain progress lines when stderr is not a terminal, one-line errors for bad specs and an
// unreachable server, WEFT_SERVER, and Ctrl-C (SIGINT) detaching `weft submit --follow` without
// cancelling the job. WEFT_PATH is the weft binary, WEFTD_PATH the server.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <google/protobuf/util/json_util.h>

#include <chrono>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "client/lib/client.h"
#include "core/io/exr_brdf.h"
#include "tests/client/test_server.h"
#include "tests/support/fabric_json.h"

namespace weft::client_test {
namespace {

using v1::Job;
constexpr uint64_t kPerTask = 4096;

struct Result {
  int exit_code = -1;
  std::string out, err;
};

// A running weft child with stdout/stderr on pipes (so neither is a terminal).
class Child {
 public:
  Child(std::vector<std::string> args, std::map<std::string, std::string> env = {}) {
    args.insert(args.begin(), WEFT_PATH);
    int o[2], e[2];
    EXPECT_EQ(pipe(o), 0);
    EXPECT_EQ(pipe(e), 0);
    pid_ = fork();
    if (pid_ == 0) {
      dup2(o[1], 1), dup2(e[1], 2);
      close(o[0]), close(e[0]), close(o[1]), close(e[1]);
      unsetenv("WEFT_SERVER");
      for (const auto& [k, v] : env) setenv(k.c_str(), v.c_str(), 1);
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
    close(o[1]), close(e[1]);
    out_fd_ = o[0], err_fd_ = e[0];
    fcntl(out_fd_, F_SETFL, O_NONBLOCK);
    fcntl(err_fd_, F_SETFL, O_NONBLOCK);
  }
  ~Child() {
    if (pid_ > 0) kill(pid_, SIGKILL), Wait();
  }
  // Reads what is available (waits up to `ms`).
  void Pump(int ms) {
    pollfd p[2] = {{out_fd_, POLLIN, 0}, {err_fd_, POLLIN, 0}};
    poll(p, 2, ms);
    char buf[4096];
    ssize_t n;
    while ((n = read(out_fd_, buf, sizeof buf)) > 0) r_.out.append(buf, n);
    while ((n = read(err_fd_, buf, sizeof buf)) > 0) r_.err.append(buf, n);
  }
  bool WaitForErr(const std::string& needle, std::chrono::seconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      Pump(50);
      if (r_.err.find(needle) != std::string::npos) return true;
    }
    return false;
  }
  void Signal(int sig) { kill(pid_, sig); }
  Result Wait() {
    int status = 0;
    while (true) {
      Pump(50);
      const pid_t w = waitpid(pid_, &status, WNOHANG);
      if (w == pid_) break;
    }
    Pump(0);
    pid_ = -1;
    r_.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return r_;
  }

 private:
  pid_t pid_ = -1;
  int out_fd_ = -1, err_fd_ = -1;
  Result r_;
};

Result RunWeft(std::vector<std::string> args, std::map<std::string, std::string> env = {}) {
  Child c(std::move(args), std::move(env));
  return c.Wait();
}

int Lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

template <typename M>
M ParseJson(const std::string& text) {
  M m;
  auto st = google::protobuf::util::JsonStringToMessage(text, &m);
  EXPECT_TRUE(st.ok()) << st.ToString() << "\n" << text;
  return m;
}

class CliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    server_ = new TestServer(dir_->path() + "/data", {"--workers", "1", "--photons-per-task", std::to_string(kPerTask)});
    ASSERT_TRUE(server_->Start());
  }
  static void TearDownTestSuite() {
    delete server_;
    delete dir_;
  }
  static std::string WriteSpec(const std::string& name, const std::string& json) {
    const std::string p = dir_->path() + "/" + name;
    std::ofstream(p) << json;
    return p;
  }
  static std::string Srv() { return server_->address(); }
  static TempDir* dir_;
  static TestServer* server_;
};
TempDir* CliTest::dir_ = nullptr;
TestServer* CliTest::server_ = nullptr;

TEST_F(CliTest, SubmitWaitJsonThenGetLsCacheStats) {
  const std::string spec = WriteSpec("small.json", SmallSpecJson(2 * kPerTask, 3));
  const Result r = RunWeft({"submit", spec, "--wait", "--json", "--server", Srv()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Job job = ParseJson<Job>(r.out);
  EXPECT_EQ(job.state(), Job::SUCCEEDED);
  EXPECT_EQ(job.name().rfind("jobs/", 0), 0u);

  const std::string out = dir_->path() + "/got.exr";
  const Result g = RunWeft({"get", job.name(), "-o", out, "--server", Srv()});
  ASSERT_EQ(g.exit_code, 0) << g.err;
  EXPECT_NE(g.out.find("wrote " + out), std::string::npos) << g.out;
  auto table = ReadBrdfExr(out);
  ASSERT_TRUE(table.ok()) << table.status().ToString();
  EXPECT_EQ(table->bands(), 3u);

  const Result ls = RunWeft({"ls", "--json", "--server", Srv()});
  ASSERT_EQ(ls.exit_code, 0) << ls.err;
  const auto list = ParseJson<v1::ListJobsResponse>(ls.out);
  bool found = false;
  for (const auto& j : list.jobs()) found |= j.name() == job.name();
  EXPECT_TRUE(found) << ls.out;
  const Result ls_text = RunWeft({"ls", "--server", Srv()});
  EXPECT_EQ(ls_text.exit_code, 0);
  EXPECT_NE(ls_text.out.find(job.name()), std::string::npos);

  // The same spec again: answered by the cache; `cache stats --json` counts it.
  const Result again = RunWeft({"submit", spec, "--wait", "--json", "--server", Srv()});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  const Result cs = RunWeft({"cache", "stats", "--json", "--server", Srv()});
  ASSERT_EQ(cs.exit_code, 0) << cs.err;
  const auto stats = ParseJson<v1::CacheStats>(cs.out);
  EXPECT_GE(stats.hits() + stats.joins(), 1);
  EXPECT_GE(stats.entries(), 1);
}

TEST_F(CliTest, FollowPrintsPlainProgressLinesWhenNotATerminal) {
  const std::string spec = WriteSpec("follow.json", SmallSpecJson(4 * kPerTask, 4));
  const Result r = RunWeft({"submit", spec, "--follow", "--server", Srv()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // No carriage returns or escape codes, at least one line with photons, the end on stdout.
  EXPECT_EQ(r.err.find('\r'), std::string::npos);
  EXPECT_EQ(r.err.find('\x1b'), std::string::npos);
  EXPECT_NE(r.err.find(" photons "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("tasks 4/4"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("succeeded"), std::string::npos) << r.out;
  // weft watch of the finished job: exit 0 at once.
  const std::string name = r.out.substr(0, r.out.find(' '));
  const Result w = RunWeft({"watch", name, "--server", Srv()});
  EXPECT_EQ(w.exit_code, 0) << w.err;
}

TEST_F(CliTest, CtrlCDetachesWithoutCancelling) {
  const std::string spec = WriteSpec("long.json", SmallSpecJson(4000 * kPerTask, 5));
  Child c({"submit", spec, "--follow", "--server", Srv()});
  ASSERT_TRUE(c.WaitForErr(" photons ", std::chrono::seconds(30)));
  c.Signal(SIGINT);
  const Result r = c.Wait();
  EXPECT_EQ(r.exit_code, 130) << r.err;
  const auto at = r.err.find("weft watch jobs/");
  ASSERT_NE(at, std::string::npos) << r.err;
  const std::string name = r.err.substr(at + 11, 5 + 32);
  Client client(ClientOptions{Srv()});
  auto job = client.Get(name);
  ASSERT_TRUE(job.ok()) << job.status().ToString() << " " << name;
  EXPECT_TRUE(job->state() == Job::QUEUED || job->state() == Job::RUNNING) << job->DebugString();
  // weft cancel, then weft watch reports the cancellation with exit 3.
  const Result cancel = RunWeft({"cancel", name, "--server", Srv()});
  EXPECT_EQ(cancel.exit_code, 0) << cancel.err;
  EXPECT_NE(cancel.out.find("cancelled"), std::string::npos);
  const Result w = RunWeft({"watch", name, "--server", Srv(), "--json"});
  EXPECT_EQ(w.exit_code, 3) << w.err;
  EXPECT_EQ(ParseJson<Job>(w.out).state(), Job::CANCELLED);
  // get of a cancelled job: it has no result.
  const Result g = RunWeft({"get", name, "-o", dir_->path() + "/none.exr", "--server", Srv()});
  EXPECT_EQ(g.exit_code, 3) << g.err;
  EXPECT_EQ(Lines(g.err), 1) << g.err;
}

TEST_F(CliTest, BadSpecsAreOneLineExit2) {
  const Result missing = RunWeft({"submit", dir_->path() + "/nope.json", "--server", Srv()});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_EQ(Lines(missing.err), 1) << missing.err;
  EXPECT_NE(missing.err.find("nope.json"), std::string::npos);

  // A field the schema does not know: rejected locally, naming it.
  const std::string typo = WriteSpec("typo.json", R"({"thread": {"radius_umm": 60}})");
  const Result t = RunWeft({"submit", typo, "--server", Srv()});
  EXPECT_EQ(t.exit_code, 2) << t.err;
  EXPECT_EQ(Lines(t.err), 1) << t.err;
  EXPECT_NE(t.err.find("radius_umm"), std::string::npos) << t.err;

  // Valid JSON, physically wrong: the server's INVALID_ARGUMENT names the field.
  std::string neg = SmallSpecJson(kPerTask, 1);
  neg.replace(neg.find("\"radius_um\": 60"), 15, "\"radius_um\": -60");
  const Result n = RunWeft({"submit", WriteSpec("neg.json", neg), "--server", Srv()});
  EXPECT_EQ(n.exit_code, 2) << n.err;
  EXPECT_EQ(Lines(n.err), 1) << n.err;
  EXPECT_NE(n.err.find("radius_um"), std::string::npos) << n.err;

  // Unknown job and bad flags.
  const Result u = RunWeft({"get", "jobs/0123456789abcdef0123456789abcdef", "-o", "/tmp/x.exr", "--server", Srv()});
  EXPECT_EQ(u.exit_code, 2) << u.err;
  EXPECT_EQ(Lines(u.err), 1) << u.err;
  EXPECT_EQ(RunWeft({"get", "jobs/x", "--server", Srv()}).exit_code, 2);  // no -o
  EXPECT_EQ(RunWeft({"submit", typo, "--wait", "--follow"}).exit_code, 2);
  EXPECT_EQ(RunWeft({"ls", "--state", "sleeping", "--server", Srv()}).exit_code, 2);
}

// A bare FabricJobSpec file (the form of examples/fabric-*.json): submitted as JobSpec.fabric; its
// thread is computed by a child job; `weft get` downloads the fabric EXR and summary.
std::string SmallFabricJson(const std::string& thread_ref) {
  return testing::SmallFabricJobJson(4096, 64, -1, thread_ref);
}

TEST_F(CliTest, SubmitFabricFileFollowGetAndBadFabricInput) {
  const std::string spec = WriteSpec("fabric.json", SmallFabricJson("t"));
  const Result r = RunWeft({"submit", spec, "--follow", "--rays", "80", "--server", Srv()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("succeeded"), std::string::npos) << r.out;
  const std::string name = r.out.substr(0, r.out.find(' '));
  const std::string out = dir_->path() + "/fabric.exr", sum = dir_->path() + "/fabric-summary.json";
  ASSERT_EQ(RunWeft({"get", name, "-o", out, "--server", Srv()}).exit_code, 0);
  ASSERT_EQ(RunWeft({"get", name, "--blob", "summary", "-o", sum, "--server", Srv()}).exit_code, 0);
  auto table = ReadBrdfExr(out);
  ASSERT_TRUE(table.ok()) << table.status().ToString();
  EXPECT_EQ(table->metadata().convention, kFabricConvention);
  EXPECT_EQ(table->metadata().photons_per_incident_bin.at(0), 80u);  // --rays reached the server
  std::ifstream in(sum);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_NE(text.str().find("weft-fabric-summary"), std::string::npos);

  // A yarn naming a thread the job does not list: the server's INVALID_ARGUMENT names the field.
  const Result bad = RunWeft({"submit", WriteSpec("fabric-bad.json", SmallFabricJson("nope")), "--server", Srv()});
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
  EXPECT_EQ(Lines(bad.err), 1) << bad.err;
  EXPECT_NE(bad.err.find("geometry.weft.thread_ref"), std::string::npos) << bad.err;
  // --rays is for fabric jobs only.
  const Result rays = RunWeft({"submit", WriteSpec("thread.json", SmallSpecJson(kPerTask, 9)), "--rays", "100",
                               "--server", Srv()});
  EXPECT_EQ(rays.exit_code, 2) << rays.err;
  EXPECT_NE(rays.err.find("--rays"), std::string::npos) << rays.err;
}

TEST(CliUnreachable, ClosedPortIsExit4WithOneLine) {
  const std::string addr = "127.0.0.1:" + std::to_string(ClosedPort());
  const Result r = RunWeft({"ls", "--server", addr, "--retry-s", "0.3"});
  EXPECT_EQ(r.exit_code, 4);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("cannot reach weftd at " + addr), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("WEFT_SERVER"), std::string::npos) << r.err;
  // The address from WEFT_SERVER when --server is absent.
  const Result e = RunWeft({"cache", "stats", "--retry-s", "0"}, {{"WEFT_SERVER", addr}});
  EXPECT_EQ(e.exit_code, 4);
  EXPECT_NE(e.err.find(addr), std::string::npos) << e.err;
  // A spec error is found before the server is contacted: exit 2, not 4.
  const Result s = RunWeft({"submit", "/nonexistent/spec.json", "--server", addr});
  EXPECT_EQ(s.exit_code, 2);
}

}  // namespace
}  // namespace weft::client_test
