#include "core/io/png_image.h"

#include <cmath>
#include <cstdio>
#include <exception>
#include <memory>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfOutputFile.h>
#include <png.h>

namespace weft {
namespace {

Status CheckSize(int w, int h, size_t n, const char* field) {
  if (w <= 0 || h <= 0 || w > 1 << 15 || h > 1 << 15) {
    return InvalidArgument(field, "size must be in 1..32768 per side, got " + std::to_string(w) + "x" + std::to_string(h));
  }
  if (n != size_t(w) * size_t(h) * 3) {
    return InvalidArgument(field, "needs width*height*3 = " + std::to_string(size_t(w) * h * 3) + " samples, got " +
                                      std::to_string(n));
  }
  return Status::Ok();
}

struct FileCloser {
  void operator()(FILE* f) const { std::fclose(f); }
};

}  // namespace

Status Image8::Validate() const { return CheckSize(width, height, rgb.size(), "image"); }

Status ImageF::Validate() const {
  WEFT_RETURN_IF_ERROR(CheckSize(width, height, rgb.size(), "image"));
  for (size_t i = 0; i < rgb.size(); ++i) {
    if (!std::isfinite(rgb[i]) || rgb[i] < 0) {
      return InvalidArgument("image.rgb[" + std::to_string(i) + "]", "must be finite and >= 0");
    }
  }
  return Status::Ok();
}

uint8_t LinearToSrgb8(double v) {
  v = v < 0 ? 0 : (v > 1 ? 1 : v);
  const double s = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055;
  return static_cast<uint8_t>(std::lround(s * 255));
}

Image8 ToneMapToSrgb(const ImageF& in, const ToneMap& tone) {
  Image8 out{in.width, in.height, std::vector<uint8_t>(in.rgb.size())};
  for (size_t i = 0; i < in.rgb.size(); ++i) {
    double x = in.rgb[i] * tone.exposure;
    if (tone.op == ToneMap::Op::kReinhard) x = x / (1 + x);
    out.rgb[i] = LinearToSrgb8(x);
  }
  return out;
}

Status WritePng(const Image8& image, const std::string& path) {
  WEFT_RETURN_IF_ERROR(image.Validate());
  std::unique_ptr<FILE, FileCloser> f(std::fopen(path.c_str(), "wb"));
  if (!f) return Status(StatusCode::kUnavailable, path + ": cannot open for writing");
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (!png) return Internal("png_create_write_struct failed");
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    return Internal("png_create_info_struct failed");
  }
  // libpng reports errors by longjmp; nothing with a destructor is created after this point.
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return Status(StatusCode::kUnavailable, path + ": libpng failed while writing");
  }
  png_init_io(png, f.get());
  png_set_IHDR(png, info, image.width, image.height, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_sRGB_gAMA_and_cHRM(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
  png_write_info(png, info);
  for (int y = 0; y < image.height; ++y) {
    png_write_row(png, const_cast<png_bytep>(image.rgb.data() + size_t(y) * image.width * 3));
  }
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  if (std::fflush(f.get()) != 0) return Status(StatusCode::kUnavailable, path + ": write failed");
  return Status::Ok();
}

Status WritePngSrgb(const ImageF& image, const std::string& path, const ToneMap& tone) {
  WEFT_RETURN_IF_ERROR(image.Validate());
  if (!(tone.exposure > 0) || !std::isfinite(tone.exposure)) {
    return InvalidArgument("tone.exposure", "must be finite and > 0");
  }
  return WritePng(ToneMapToSrgb(image, tone), path);
}

Status WriteExrRgb(const ImageF& image, const std::string& path) {
  WEFT_RETURN_IF_ERROR(image.Validate());
  try {
    Imf::Header h(image.width, image.height);
    h.compression() = Imf::ZIP_COMPRESSION;
    Imf::FrameBuffer fb;
    const char* names[3] = {"R", "G", "B"};
    for (int c = 0; c < 3; ++c) {
      h.channels().insert(names[c], Imf::Channel(Imf::FLOAT));
      fb.insert(names[c], Imf::Slice(Imf::FLOAT, (char*)(image.rgb.data() + c), 3 * sizeof(float),
                                     size_t(image.width) * 3 * sizeof(float)));
    }
    Imf::OutputFile out(path.c_str(), h);
    out.setFrameBuffer(fb);
    out.writePixels(image.height);
  } catch (const std::exception& e) {
    return Status(StatusCode::kUnavailable, path + ": cannot write: " + e.what());
  }
  return Status::Ok();
}

}  // namespace weft
