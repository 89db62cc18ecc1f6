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
#include "tests/support/thread_json.h"
#include "tests/support/weftd_launcher.h"

#include "proto/convert/thread_convert.h"
#include "weft/v1/service.pb.h"

namespace weft::client_test {

// A temporary directory named weft_client_XXXXXX (tests/support/process_helpers.h).
class TempDir : public weft::testing::TempDir {
 public:
  TempDir() : weft::testing::TempDir("weft_client_") {}
};

using weft::testing::PollUntil;

// weftd with its own data directory (tests/support/weftd_launcher.h). Start() binds port 0 the
// first time and the same port on later starts (so a client keeps its address across a restart).
class TestServer : public weft::testing::WeftdLauncher {
 public:
  TestServer(std::string data_dir, std::vector<std::string> extra)
      : WeftdLauncher(std::move(data_dir), std::move(extra), weft::testing::RestartPort::kSame) {}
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

// A small thread job (tests/support/thread_json.h), as JSON and as a JobSpec.
inline std::string SmallSpecJson(uint64_t photons, uint64_t seed) {
  return weft::testing::SmallThreadJobJson(photons, seed);
}
inline weft::v1::JobSpec SmallSpec(uint64_t photons, uint64_t seed) {
  return weft::testing::SmallThreadJobSpec(photons, seed);
}

}  // namespace weft::client_test
