// Raster images out: 8-bit RGB as PNG, and linear float RGB (renders) as a tone-mapped sRGB PNG or
// as an OpenEXR file.
// Conventions: row-major, top row first, interleaved RGB. Float images hold linear radiometric RGB
// (no gamma); 8-bit images hold display values (sRGB encoded).
// Thread safety: pure functions; concurrent calls on different paths are fine.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/base/status.h"

namespace weft {

struct Image8 {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;  // width * height * 3
  Status Validate() const;
};

struct ImageF {
  int width = 0, height = 0;
  std::vector<float> rgb;  // width * height * 3, linear
  Status Validate() const;  // also rejects NaN and negative values
};

struct ToneMap {
  enum class Op {
    kClamp,     // v * exposure, clipped to [0, 1]
    kReinhard,  // x / (1 + x) with x = v * exposure, per channel
  };
  Op op = Op::kClamp;
  double exposure = 1.0;  // > 0
};

// Encodes linear [0, 1] to 8-bit sRGB (IEC 61966-2-1 transfer function), rounded to nearest.
uint8_t LinearToSrgb8(double linear);
Image8 ToneMapToSrgb(const ImageF& image, const ToneMap& tone = {});

Status WritePng(const Image8& image, const std::string& path);
Status WritePngSrgb(const ImageF& image, const std::string& path, const ToneMap& tone = {});
// FLOAT channels R, G, B, ZIP compression; linear values as given.
Status WriteExrRgb(const ImageF& image, const std::string& path);

}  // namespace weft
