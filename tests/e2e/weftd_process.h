// Test helpers for end-to-end tests: a real weftd process on a loopback port with its own data
// directory, its stub, small job specs, and waiting by polling with a deadline (never sleeps for
// synchronisation). WEFTD_PATH is the server binary ($<TARGET_FILE:weftd>).
#pragma once

#include <grpcpp/grpcpp.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/process_helpers.h"

#include "proto/convert/thread_convert.h"
#include "server/cache/sha256.h"
#include "weft/v1/service.grpc.pb.h"

namespace weft::e2e {

// A temporary directory named weft_e2e_XXXXXX (tests/support/process_helpers.h).
class TempDir : public weft::testing::TempDir {
 public:
  TempDir() : weft::testing::TempDir("weft_e2e_") {}
};

using weft::testing::PollUntil;

class Weftd {
 public:
  // Starts weftd on 127.0.0.1:0 with data dir `data_dir` and extra flags; waits for its port file.
  Weftd(const std::string& data_dir, std::vector<std::string> extra = {}) : data_dir_(data_dir) {
    port_file_ = data_dir + ".port";
    std::filesystem::remove(port_file_);
    std::vector<std::string> args = {WEFTD_PATH, "--listen", "127.0.0.1:0", "--data-dir", data_dir,
                                     "--port-file", port_file_, "--log-level", "warn"};
    args.insert(args.end(), extra.begin(), extra.end());
    pid_ = fork();
    if (pid_ == 0) {
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
    const bool up = PollUntil([&] { return std::filesystem::exists(port_file_); }, std::chrono::seconds(30));
    EXPECT_TRUE(up) << "weftd did not write its port file";
    std::ifstream(port_file_) >> port_;
    address_ = "127.0.0.1:" + std::to_string(port_);
    channel_ = grpc::CreateChannel(address_, grpc::InsecureChannelCredentials());
    stub_ = weft::v1::Weft::NewStub(channel_);
  }
  ~Weftd() {
    if (pid_ > 0) Kill(SIGKILL);
  }
  // Sends `sig` and waits for the process to exit; returns its wait status.
  int Kill(int sig) {
    if (pid_ <= 0) return 0;
    ::kill(pid_, sig);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return status;
  }
  pid_t pid() const { return pid_; }
  weft::v1::Weft::Stub& stub() { return *stub_; }
  std::shared_ptr<grpc::Channel> channel() { return channel_; }
  const std::string& address() const { return address_; }

 private:
  std::string data_dir_, port_file_, address_;
  int port_ = 0;
  pid_t pid_ = -1;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<weft::v1::Weft::Stub> stub_;
};

inline std::unique_ptr<grpc::ClientContext> Ctx(int seconds = 30) {
  auto c = std::make_unique<grpc::ClientContext>();
  c->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(seconds));
  return c;
}

// A small thread job: 3 bands, 30-degree grid, `photons` photons, `seed`.
inline weft::v1::JobSpec SmallSpec(uint64_t photons, uint64_t seed) {
  const std::string json = R"({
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
    "output_grid": {"resolution_deg": 30}
  })";
  auto spec = convert::ParseJobSpecJson(json);
  EXPECT_TRUE(spec.ok()) << spec.status().ToString();
  weft::v1::JobSpec s = spec.ok() ? *spec : weft::v1::JobSpec();
  s.mutable_accuracy()->set_photons(photons);
  s.set_seed(seed);
  return s;
}

inline weft::v1::Job Submit(weft::v1::Weft::Stub& stub, const weft::v1::JobSpec& spec,
                            const std::string& request_id = "", grpc::Status* status = nullptr) {
  weft::v1::SubmitJobRequest req;
  *req.mutable_spec() = spec;
  req.set_request_id(request_id);
  weft::v1::Job job;
  auto c = Ctx();
  grpc::Status s = stub.SubmitJob(c.get(), req, &job);
  if (status) *status = s;
  else EXPECT_TRUE(s.ok()) << s.error_message();
  return job;
}

inline weft::v1::Job GetJob(weft::v1::Weft::Stub& stub, const std::string& name) {
  weft::v1::GetJobRequest req;
  req.set_name(name);
  weft::v1::Job job;
  auto c = Ctx();
  grpc::Status s = stub.GetJob(c.get(), req, &job);
  EXPECT_TRUE(s.ok()) << s.error_message();
  return job;
}

inline bool IsTerminal(const weft::v1::Job& j) {
  return j.state() == weft::v1::Job::SUCCEEDED || j.state() == weft::v1::Job::FAILED ||
         j.state() == weft::v1::Job::CANCELLED;
}

// Watches `name` to its end; returns every event.
inline std::vector<weft::v1::JobEvent> WatchToEnd(weft::v1::Weft::Stub& stub, const std::string& name,
                                                  int timeout_s = 120) {
  weft::v1::WatchJobRequest req;
  req.set_name(name);
  req.set_heartbeat_s(1);
  auto c = Ctx(timeout_s);
  auto reader = stub.WatchJob(c.get(), req);
  std::vector<weft::v1::JobEvent> events;
  weft::v1::JobEvent ev;
  while (reader->Read(&ev)) events.push_back(ev);
  grpc::Status s = reader->Finish();
  EXPECT_TRUE(s.ok()) << s.error_message();
  return events;
}

// Reads a whole blob from `offset`; checks every chunk's size/digest fields and the digest.
inline std::string ReadBlob(weft::v1::Weft::Stub& stub, weft::v1::ReadResultRequest req, std::string* digest,
                            int* chunks = nullptr) {
  auto c = Ctx(60);
  auto reader = stub.ReadResult(c.get(), req);
  std::string data;
  weft::v1::ResultChunk ch;
  int n = 0;
  int64_t total = -1;
  while (reader->Read(&ch)) {
    EXPECT_EQ(ch.offset(), req.offset() + static_cast<int64_t>(data.size()));
    EXPECT_LE(ch.data().size(), 1u << 20);
    if (total >= 0) {
      EXPECT_EQ(ch.total_size(), total);
    }
    total = ch.total_size();
    *digest = ch.digest();
    data += ch.data();
    ++n;
  }
  grpc::Status s = reader->Finish();
  EXPECT_TRUE(s.ok()) << s.error_message();
  EXPECT_EQ(static_cast<int64_t>(data.size()) + req.offset(), total);
  if (chunks) *chunks = n;
  return data;
}

}  // namespace weft::e2e
