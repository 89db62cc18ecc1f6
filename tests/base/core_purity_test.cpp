// core/ is the engine with no transport code: it must never include gRPC or Protobuf headers.
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#ifndef WEFT_SOURCE_DIR
#error "WEFT_SOURCE_DIR must be defined"
#endif

TEST(CorePurity, NoGrpcOrProtobufIncludesInCore) {
  namespace fs = std::filesystem;
  const fs::path core = fs::path(WEFT_SOURCE_DIR) / "core";
  ASSERT_TRUE(fs::exists(core));
  int files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(core)) {
    if (!entry.is_regular_file()) continue;
    const auto ext = entry.path().extension().string();
    if (ext != ".h" && ext != ".cpp" && ext != ".txt") continue;
    ++files;
    std::ifstream in(entry.path());
    std::string line;
    int lineno = 0;
    while (std::getline(in, line)) {
      ++lineno;
      const bool include = line.find("#include") != std::string::npos;
      const bool link = line.find("target_link_libraries") != std::string::npos ||
                        line.find("DEPS") != std::string::npos;
      if (include || link) {
        EXPECT_EQ(line.find("grpc"), std::string::npos) << entry.path() << ":" << lineno << ": " << line;
        EXPECT_EQ(line.find("protobuf"), std::string::npos) << entry.path() << ":" << lineno << ": " << line;
        EXPECT_EQ(line.find(".pb.h"), std::string::npos) << entry.path() << ":" << lineno << ": " << line;
        EXPECT_EQ(line.find("weft_proto"), std::string::npos) << entry.path() << ":" << lineno << ": " << line;
      }
    }
  }
  EXPECT_GT(files, 3);
}
