// Test helpers shared by tests/client and tests/cli: a real weftd process on loopback (port 0 the
// first time, then the same port again after a restart), a temporary directory, small job specs,
// and polling with a deadline (no sleeps for synchronisation). WEFTD_PATH is $<TARGET_FILE:weftd>.
#pragma once

#include <signal.h>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/process_helpers.h"

#include "proto/convert/thread_convert.h"
#include "weft/v1/service.pb.h"

namespace weft::client_test {

// A temporary directory named weft_client_XXXXXX (tests/support/process_helpers.h).
class TempDir : public weft::testing::TempDir {
 public:
  TempDir() : weft::testing::TempDir("weft_client_") {}
};

using weft::testing::PollUntil;

// weftd with its own data directory. Start() binds port 0 the first time and the same port on
// later starts (so a client keeps its address across a restart).
class TestServer {
 public:
  TestServer(std::string data_dir, std::vector<std::string> extra)
      : data_dir_(std::move(data_dir)), extra_(std::move(extra)) {}
  ~TestServer() { Stop(SIGKILL); }

  bool Start() {
    const std::string port_file = data_dir_ + ".port";
    std::filesystem::remove(port_file);
    std::vector<std::string> args = {WEFTD_PATH, "--listen", "127.0.0.1:" + std::to_string(port_), "--data-dir",
                                     data_dir_, "--port-file", port_file, "--log-level", "warn"};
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
  // Sends `sig` and reaps the process.
  void Stop(int sig) {
    if (pid_ <= 0) return;
    ::kill(pid_, sig);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
  }
  // Sends `sig` without waiting (SIGSTOP / SIGCONT).
  void Signal(int sig) {
    if (pid_ > 0) ::kill(pid_, sig);
  }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  int port() const { return port_; }

 private:
  std::string data_dir_;
  std::vector<std::string> extra_;
  int port_ = 0;
  pid_t pid_ = -1;
};

// A loopback port with nothing listening (bound then closed; the kernel will not reuse it at once).
inline int ClosedPort() {
  int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(fd);
  return ntohs(a.sin_port);
}

// A small thread job as JSON (3 bands, 30-degree grid); photons and seed as given.
inline std::string SmallSpecJson(uint64_t photons, uint64_t seed) {
  return R"({
    "thread": {
      "radius_um": 60,
      "medium": {
        "host_index": 1.557,
        "host_absorption_per_um": {"wavelengths_nm": [450, 650], "values": [0.02, 0.001]},
        "particles": [{"name": "wax", "n": {"values": [1.45]}, "radius_um": 0.5, "volume_fraction": 0.03}]
      },
      "surface": {"roughness": 0.3}
    },
    "spectral_grid": {"wavelengths_nm": [450, 550, 650]},
    "output_grid": {"resolution_deg": 30},
    "accuracy": {"photons": ")" + std::to_string(photons) + R"("},
    "seed": ")" + std::to_string(seed) + R"("
  })";
}

inline weft::v1::JobSpec SmallSpec(uint64_t photons, uint64_t seed) {
  auto spec = convert::ParseJobSpecJson(SmallSpecJson(photons, seed));
  EXPECT_TRUE(spec.ok()) << spec.status().ToString();
  return spec.ok() ? *spec : weft::v1::JobSpec();
}

}  // namespace weft::client_test
