// One weftd process for the service tests (tests/client, tests/cli, tests/e2e): weftd on loopback
// with its own data directory, started by fork/exec and waited for through its port file (polling
// with a deadline, never sleeping for synchronisation). No gRPC here: the e2e tests add their stub
// on top (tests/e2e/weftd_process.h). WEFTD_PATH is $<TARGET_FILE:weftd>.
#pragma once

#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "tests/support/process_helpers.h"

namespace weft::testing {

// What port a second Start() of the same launcher binds.
enum class RestartPort {
  kSame,  // the port of the first start (a client keeps its address across a restart)
  kNew,   // port 0 again: the kernel picks a fresh one
};

class WeftdLauncher {
 public:
  WeftdLauncher(std::string data_dir, std::vector<std::string> extra, RestartPort restart = RestartPort::kNew)
      : data_dir_(std::move(data_dir)), extra_(std::move(extra)), restart_(restart) {}
  ~WeftdLauncher() { Stop(SIGKILL); }
  WeftdLauncher(const WeftdLauncher&) = delete;
  WeftdLauncher& operator=(const WeftdLauncher&) = delete;

  // Starts weftd (port 0 the first time; then as `restart` says) and waits up to 30 s for its port
  // file. False if it did not come up.
  bool Start() {
    const std::string port_file = data_dir_ + ".port";
    std::filesystem::remove(port_file);
    const int listen_port = restart_ == RestartPort::kSame ? port_ : 0;
    std::vector<std::string> args = {WEFTD_PATH,  "--listen",  "127.0.0.1:" + std::to_string(listen_port),
                                     "--data-dir", data_dir_, "--port-file",
                                     port_file,    "--log-level", "warn"};
    args.insert(args.end(), extra_.begin(), extra_.end());
    pid_ = fork();
    if (pid_ == 0) {
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
    if (!PollUntil([&] { return std::filesystem::exists(port_file); }, std::chrono::seconds(30))) return false;
    std::ifstream(port_file) >> port_;
    return port_ > 0;
  }
  // Sends `sig` and reaps the process; returns its wait status (0 if it was not running).
  int Stop(int sig) {
    if (pid_ <= 0) return 0;
    ::kill(pid_, sig);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return status;
  }
  // Sends `sig` without waiting (SIGSTOP / SIGCONT).
  void Signal(int sig) {
    if (pid_ > 0) ::kill(pid_, sig);
  }
  pid_t pid() const { return pid_; }
  int port() const { return port_; }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }

 private:
  std::string data_dir_;
  std::vector<std::string> extra_;
  RestartPort restart_;
  int port_ = 0;
  pid_t pid_ = -1;
};

}  // namespace weft::testing
