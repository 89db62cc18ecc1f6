// weftd options (flags and config file) and the one weft::Status -> grpc::Status mapping.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "server/service/grpc_status.h"
#include "server/service/job_manager.h"
#include "server/weftd/options.h"

namespace weft::server {
namespace {

TEST(WeftdOptions, DefaultsFlagsAndConfigFile) {
  auto d = ParseWeftdOptions({});
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->listen, "127.0.0.1:50051");
  EXPECT_EQ(d->workers, 0);
  EXPECT_EQ(d->checkpoint_ms, 2000);
  EXPECT_EQ(ParseWeftdOptions({"--checkpoint-ms", "250"})->checkpoint_ms, 250);
  const std::string path = ::testing::TempDir() + "/weftd_options_test.conf";
  std::ofstream(path) << "# team server\nworkers = 3\ncache-max-bytes=1000000 # 1 MB\nlisten = 127.0.0.1:0\n";
  auto o = ParseWeftdOptions({"--config", path, "--workers=5", "--data-dir", "/tmp/x"});
  ASSERT_TRUE(o.ok()) << o.status().ToString();
  EXPECT_EQ(o->workers, 5);  // the flag wins
  EXPECT_EQ(o->cache_max_bytes, 1000000);
  EXPECT_EQ(o->listen, "127.0.0.1:0");
  EXPECT_EQ(o->data_dir, "/tmp/x");
  std::remove(path.c_str());
}

TEST(WeftdOptions, BadValuesNameTheFlag) {
  auto a = ParseWeftdOptions({"--workers", "-2"});
  ASSERT_EQ(a.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(a.status().message().rfind("--workers", 0), 0u) << a.status().message();
  EXPECT_EQ(ParseWeftdOptions({"--bogus", "1"}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ParseWeftdOptions({"--listen", "nocolon"}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ParseWeftdOptions({"--workers"}).status().code(), StatusCode::kInvalidArgument);
  for (const char* v : {"10", "0", "-5", "2.5", "7200000"}) {
    auto c = ParseWeftdOptions({"--checkpoint-ms", v});
    ASSERT_EQ(c.status().code(), StatusCode::kInvalidArgument) << v;
    EXPECT_EQ(c.status().message().rfind("--checkpoint-ms", 0), 0u) << c.status().message();
  }
  EXPECT_EQ(ParseWeftdOptions({"--config", "/nonexistent/weftd.conf"}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ParseWeftdOptions({"--help"}).status().code(), StatusCode::kOutOfRange);
}

TEST(GrpcStatus, EveryCodeMapsByName) {
  EXPECT_TRUE(ToGrpcStatus(Status::Ok()).ok());
  const std::pair<StatusCode, grpc::StatusCode> pairs[] = {
      {StatusCode::kInvalidArgument, grpc::StatusCode::INVALID_ARGUMENT},
      {StatusCode::kFailedPrecondition, grpc::StatusCode::FAILED_PRECONDITION},
      {StatusCode::kResourceExhausted, grpc::StatusCode::RESOURCE_EXHAUSTED},
      {StatusCode::kNotFound, grpc::StatusCode::NOT_FOUND},
      {StatusCode::kAlreadyExists, grpc::StatusCode::ALREADY_EXISTS},
      {StatusCode::kCancelled, grpc::StatusCode::CANCELLED},
      {StatusCode::kDeadlineExceeded, grpc::StatusCode::DEADLINE_EXCEEDED},
      {StatusCode::kUnavailable, grpc::StatusCode::UNAVAILABLE},
      {StatusCode::kDataLoss, grpc::StatusCode::DATA_LOSS},
      {StatusCode::kOutOfRange, grpc::StatusCode::OUT_OF_RANGE},
      {StatusCode::kInternal, grpc::StatusCode::INTERNAL}};
  for (const auto& [ours, theirs] : pairs) {
    const grpc::Status g = ToGrpcStatus(Status(ours, "spec.x: why"));
    EXPECT_EQ(g.error_code(), theirs) << StatusCodeName(ours);
    EXPECT_EQ(g.error_message(), "spec.x: why");
  }
}

TEST(JobName, Validation) {
  EXPECT_TRUE(ValidateJobName("jobs/0123456789abcdef0123456789abcdef").ok());
  for (const char* bad : {"", "jobs/", "job/0123456789abcdef0123456789abcdef", "jobs/0123456789ABCDEF0123456789abcdef",
                          "jobs/0123456789abcdef0123456789abcde"})
    EXPECT_EQ(ValidateJobName(bad).code(), StatusCode::kInvalidArgument) << bad;
}

}  // namespace
}  // namespace weft::server
