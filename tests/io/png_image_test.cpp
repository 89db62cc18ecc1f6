#include "core/io/png_image.h"

#include <unistd.h>

#include <cstring>
#include <filesystem>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfInputFile.h>
#include <png.h>
#include <gtest/gtest.h>

namespace weft {
namespace {

namespace fs = std::filesystem;

std::string Scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("weft_image_test_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return (d / name).string();
}

TEST(PngImage, SrgbTransfer) {
  EXPECT_EQ(LinearToSrgb8(0), 0);
  EXPECT_EQ(LinearToSrgb8(1), 255);
  EXPECT_EQ(LinearToSrgb8(2), 255);
  EXPECT_EQ(LinearToSrgb8(-1), 0);
  // IEC 61966-2-1: 0.5 linear -> 0.7354 -> 188; the linear segment: 0.002 -> 12.92 * 0.002 -> 7.
  EXPECT_EQ(LinearToSrgb8(0.5), 188);
  EXPECT_EQ(LinearToSrgb8(0.002), 7);
  ImageF im{1, 1, {1.0f, 3.0f, 0.0f}};
  const Image8 r = ToneMapToSrgb(im, {ToneMap::Op::kReinhard, 1.0});
  EXPECT_EQ(r.rgb[0], LinearToSrgb8(0.5));
  EXPECT_EQ(r.rgb[1], LinearToSrgb8(0.75));
  EXPECT_EQ(r.rgb[2], 0);
}

TEST(PngImage, WritesPngAndExr) {
  ImageF im{64, 32, std::vector<float>(64 * 32 * 3)};
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 64; ++x) {
      float* p = &im.rgb[(y * 64 + x) * 3];
      p[0] = x / 63.0f, p[1] = y / 31.0f, p[2] = 0.25f;
    }
  const std::string png = Scratch("ramp.png"), exr = Scratch("ramp.exr");
  ASSERT_TRUE(WritePngSrgb(im, png).ok());
  png_image d{};
  d.version = PNG_IMAGE_VERSION;
  ASSERT_TRUE(png_image_begin_read_from_file(&d, png.c_str()));
  d.format = PNG_FORMAT_RGB;
  std::vector<uint8_t> px(PNG_IMAGE_SIZE(d));
  ASSERT_TRUE(png_image_finish_read(&d, nullptr, px.data(), 0, nullptr));
  EXPECT_EQ(d.width, 64u);
  EXPECT_EQ(d.height, 32u);
  EXPECT_EQ(px[(31 * 64 + 63) * 3 + 0], 255);
  EXPECT_EQ(px[(31 * 64 + 63) * 3 + 2], LinearToSrgb8(0.25));
  png_image_free(&d);

  ASSERT_TRUE(WriteExrRgb(im, exr).ok());
  Imf::InputFile in(exr.c_str());
  std::vector<float> back(im.rgb.size());
  Imf::FrameBuffer fb;
  const char* names[3] = {"R", "G", "B"};
  for (int c = 0; c < 3; ++c) {
    fb.insert(names[c], Imf::Slice(Imf::FLOAT, (char*)(back.data() + c), 3 * sizeof(float), 64 * 3 * sizeof(float)));
  }
  in.setFrameBuffer(fb);
  in.readPixels(0, 31);
  EXPECT_EQ(std::memcmp(back.data(), im.rgb.data(), back.size() * sizeof(float)), 0);
  fs::remove_all(fs::path(png).parent_path());
}

TEST(PngImage, RejectsBadImages) {
  ImageF bad{2, 2, std::vector<float>(11)};
  EXPECT_EQ(WritePngSrgb(bad, Scratch("bad.png")).code(), StatusCode::kInvalidArgument);
  ImageF nan{1, 1, {0.f, NAN, 0.f}};
  EXPECT_EQ(WriteExrRgb(nan, Scratch("bad.exr")).code(), StatusCode::kInvalidArgument);
  ImageF ok{1, 1, {0.f, 0.f, 0.f}};
  EXPECT_EQ(WritePngSrgb(ok, Scratch("e.png"), {ToneMap::Op::kClamp, 0.0}).code(), StatusCode::kInvalidArgument);
  fs::remove_all(fs::path(Scratch("x")).parent_path());
}

}  // namespace
}  // namespace weft
