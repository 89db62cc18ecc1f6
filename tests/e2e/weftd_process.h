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
#include "tests/support/thread_json.h"
#include "tests/support/weftd_launcher.h"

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

// weftd (tests/support/weftd_launcher.h) started on 127.0.0.1:0 at construction, with a channel and
// a stub to it. A restart is a new Weftd on the same data directory (a new port).
class Weftd {
 public:
  // Starts weftd with data dir `data_dir` and extra flags; waits for its port file.
  Weftd(const std::string& data_dir, std::vector<std::string> extra = {})
      : process_(data_dir, std::move(extra), weft::testing::RestartPort::kNew) {
    const bool up = process_.Start();
    EXPECT_TRUE(up) << "weftd did not write its port file";
    channel_ = grpc::CreateChannel(address(), grpc::InsecureChannelCredentials());
    stub_ = weft::v1::Weft::NewStub(channel_);
  }
  // Sends `sig` and waits for the process to exit; returns its wait status.
  int Kill(int sig) { return process_.Stop(sig); }
  pid_t pid() const { return process_.pid(); }
  weft::v1::Weft::Stub& stub() { return *stub_; }
  std::shared_ptr<grpc::Channel> channel() { return channel_; }
  std::string address() const { return process_.address(); }

 private:
  weft::testing::WeftdLauncher process_;  // killed (SIGKILL) at destruction if still running
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<weft::v1::Weft::Stub> stub_;
};

inline std::unique_ptr<grpc::ClientContext> Ctx(int seconds = 30) {
  auto c = std::make_unique<grpc::ClientContext>();
  c->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(seconds));
  return c;
}

// A small thread job (tests/support/thread_json.h): `photons` photons, `seed`.
inline weft::v1::JobSpec SmallSpec(uint64_t photons, uint64_t seed) {
  return weft::testing::SmallThreadJobSpec(photons, seed);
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
