#include "core/io/exr_brdf.h"

#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <exception>
#include <filesystem>
#include <set>
#include <system_error>
#include <vector>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIO.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>
#include <ImfTestFile.h>

#include "core/io/json_text.h"

namespace weft {
namespace {

namespace fs = std::filesystem;
namespace jt = json_text;

constexpr char kLayout[] =
    "pixel (x, y): y = ti * n_phi_in + pi, x = to * n_phi_out + po; bin (ti, pi, to, po) of the axes "
    "weft.theta_in.edges_rad, weft.phi_in.edges_rad, weft.theta_out.edges_rad, weft.phi_out.edges_rad; "
    "channels weft.value_channels (BRDF) and weft.error_channels (standard error), one per band of "
    "weft.wavelengths_nm; directions point away from the surface, theta from +z, phi from +x towards +y";

const char* kAxisAttr[4] = {"weft.theta_in.edges_rad", "weft.phi_in.edges_rad", "weft.theta_out.edges_rad",
                            "weft.phi_out.edges_rad"};

// Reads a string attribute, or explains why it cannot.
Status GetString(const Imf::Header& h, const std::string& path, const char* name, std::string* out) {
  const auto it = h.find(name);
  if (it == h.end()) return DataLoss(path + ": missing attribute " + name);
  const auto* a = dynamic_cast<const Imf::StringAttribute*>(&it.attribute());
  if (!a) {
    return DataLoss(path + ": attribute " + std::string(name) + " must be a string, is " + it.attribute().typeName());
  }
  *out = a->value();
  return Status::Ok();
}

Status Bad(const std::string& path, const char* name, const std::string& why) {
  return DataLoss(path + ": attribute " + std::string(name) + ": " + why);
}

Status WriteImpl(const TabulatedBrdf& brdf, const std::string& path) {
  const BrdfGrid& g = brdf.grid();
  const BrdfMetadata& m = brdf.metadata();
  const size_t nb = brdf.bands();
  const size_t width = g.outgoing_bins(), height = g.incident_bins();
  if (width > (1u << 30) / nb || height > (1u << 30)) {
    return InvalidArgument("grid", "too large for one EXR image");
  }
  std::vector<std::string> fnames, enames;
  std::set<std::string> unique;
  for (double wl : m.wavelengths_nm) {
    fnames.push_back(BrdfChannelName(wl, false));
    enames.push_back(BrdfChannelName(wl, true));
    if (!unique.insert(fnames.back()).second) {
      return InvalidArgument("metadata.wavelengths_nm", "two bands share the channel name " + fnames.back());
    }
  }

  Imf::Header h(static_cast<int>(width), static_cast<int>(height));
  h.compression() = Imf::ZIP_COMPRESSION;
  auto str = [&h](const char* name, const std::string& v) { h.insert(name, Imf::StringAttribute(v)); };
  str("weft.format", kBrdfExrFormat);
  h.insert("weft.format_version", Imf::IntAttribute(kBrdfExrFormatVersion));
  str("weft.layout", kLayout);
  str("weft.convention", m.convention);
  str("weft.value_units", m.value_units);
  str("weft.angle_units", "rad");
  str("weft.wavelength_units", "nm");
  const BrdfAxis* axes[4] = {&g.theta_in, &g.phi_in, &g.theta_out, &g.phi_out};
  for (int k = 0; k < 4; ++k) str(kAxisAttr[k], jt::DoubleArray(axes[k]->edges()));
  str("weft.shape", jt::UintArray({g.theta_in.bins(), g.phi_in.bins(), g.theta_out.bins(), g.phi_out.bins(), nb}));
  str("weft.wavelengths_nm", jt::DoubleArray(m.wavelengths_nm));
  str("weft.value_channels", jt::StringArray(fnames));
  str("weft.error_channels", jt::StringArray(enames));
  str("weft.job_spec", m.job_spec_json);
  str("weft.model_version", m.model_version);
  str("weft.photons_per_incident_bin", jt::UintArray(m.photons_per_incident_bin));
  str("weft.photons_total", std::to_string(m.total_photons()));
  str("weft.error_estimates", jt::NumberObject(m.error_estimates));

  // The table's layout is pixel-major with bands innermost, so each channel is a strided view.
  const size_t xs = nb * sizeof(float), ys = width * xs;
  Imf::FrameBuffer fb;
  for (size_t b = 0; b < nb; ++b) {
    h.channels().insert(fnames[b], Imf::Channel(Imf::FLOAT));
    h.channels().insert(enames[b], Imf::Channel(Imf::FLOAT));
    fb.insert(fnames[b], Imf::Slice(Imf::FLOAT, (char*)(brdf.values().data() + b), xs, ys));
    fb.insert(enames[b], Imf::Slice(Imf::FLOAT, (char*)(brdf.stderrs().data() + b), xs, ys));
  }
  const std::string tmp = path + ".tmp";
  try {
    Imf::OutputFile out(tmp.c_str(), h);
    out.setFrameBuffer(fb);
    out.writePixels(static_cast<int>(height));
  } catch (const std::exception& e) {
    std::error_code ec;
    fs::remove(tmp, ec);
    return Status(StatusCode::kUnavailable, path + ": cannot write: " + e.what());
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    return Status(StatusCode::kUnavailable, path + ": cannot rename into place: " + ec.message());
  }
  return Status::Ok();
}

StatusOr<TabulatedBrdf> ReadFromInput(Imf::InputFile& in, const std::string& path);

StatusOr<TabulatedBrdf> ReadImpl(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return NotFound(path + ": no such file");
  if (!Imf::isOpenExrFile(path.c_str())) {
    return InvalidArgument(path, "not an OpenEXR file");
  }
  Imf::InputFile in(path.c_str());
  return ReadFromInput(in, path);
}

// The header and pixels of an opened file; `path` names the source in messages.
StatusOr<TabulatedBrdf> ReadFromInput(Imf::InputFile& in, const std::string& path) {
  const Imf::Header& h = in.header();

  // Ours?
  std::string s;
  if (h.find("weft.format") == h.end()) {
    return InvalidArgument(path, "not a Weft BRDF file (OpenEXR without the weft.format attribute)");
  }
  WEFT_RETURN_IF_ERROR(GetString(h, path, "weft.format", &s));
  if (s != kBrdfExrFormat) {
    return InvalidArgument(path, "not a Weft BRDF file (weft.format is \"" + s + "\", expected \"" +
                                     kBrdfExrFormat + "\")");
  }
  const auto* ver = h.findTypedAttribute<Imf::IntAttribute>("weft.format_version");
  if (!ver) return DataLoss(path + ": missing int attribute weft.format_version");
  if (ver->value() != kBrdfExrFormatVersion) {
    return FailedPrecondition(path + ": format version " + std::to_string(ver->value()) +
                              " not supported (this build reads version " +
                              std::to_string(kBrdfExrFormatVersion) + ")");
  }

  // Grid.
  BrdfGrid g;
  BrdfAxis* axes[4] = {&g.theta_in, &g.phi_in, &g.theta_out, &g.phi_out};
  for (int k = 0; k < 4; ++k) {
    WEFT_RETURN_IF_ERROR(GetString(h, path, kAxisAttr[k], &s));
    std::vector<double> e;
    if (!jt::ParseDoubleArray(s, &e)) return Bad(path, kAxisAttr[k], "not a JSON array of numbers");
    auto ax = (k % 2 == 0) ? BrdfAxis::Theta(std::move(e), kAxisAttr[k]) : BrdfAxis::Phi(std::move(e), kAxisAttr[k]);
    if (!ax.ok()) return DataLoss(path + ": " + ax.status().message());
    *axes[k] = std::move(ax).value();
  }

  // Metadata.
  BrdfMetadata m;
  WEFT_RETURN_IF_ERROR(GetString(h, path, "weft.wavelengths_nm", &s));
  if (!jt::ParseDoubleArray(s, &m.wavelengths_nm)) {
    return Bad(path, "weft.wavelengths_nm", "not a JSON array of numbers");
  }
  WEFT_RETURN_IF_ERROR(GetString(h, path, "weft.convention", &m.convention));
  WEFT_RETURN_IF_ERROR(GetString(h, path, "weft.value_units", &m.value_units));
  WEFT_RETURN_IF_ERROR(GetString(h, path, "weft.job_spec", &m.job_spec_json));
  WEFT_RETURN_IF_ERROR(GetString(h, path, "weft.model_version", &m.model_version));
  WEFT_RETURN_IF_ERROR(GetString(h, path, "weft.photons_per_incident_bin", &s));
  if (!jt::ParseUintArray(s, &m.photons_per_incident_bin)) {
    return Bad(path, "weft.photons_per_incident_bin", "not a JSON array of non-negative integers");
  }
  WEFT_RETURN_IF_ERROR(GetString(h, path, "weft.photons_total", &s));
  if (s != std::to_string(m.total_photons())) {
    return Bad(path, "weft.photons_total", "\"" + s + "\" is not the sum of weft.photons_per_incident_bin (" +
                                               std::to_string(m.total_photons()) + ")");
  }
  WEFT_RETURN_IF_ERROR(GetString(h, path, "weft.error_estimates", &s));
  if (!jt::ParseNumberObject(s, &m.error_estimates)) {
    return Bad(path, "weft.error_estimates", "not a JSON object of numbers");
  }
  Status ms = ValidateBrdfMetadata(m, g.incident_bins());
  if (!ms.ok()) return DataLoss(path + ": " + ms.message());
  const size_t nb = m.wavelengths_nm.size();

  // Shape: attribute, axes and image size must agree.
  WEFT_RETURN_IF_ERROR(GetString(h, path, "weft.shape", &s));
  std::vector<uint64_t> shape;
  const std::vector<uint64_t> want = {g.theta_in.bins(), g.phi_in.bins(), g.theta_out.bins(), g.phi_out.bins(), nb};
  if (!jt::ParseUintArray(s, &shape) || shape != want) {
    return Bad(path, "weft.shape", s + " does not match the axes and bands " + jt::UintArray(want));
  }
  const Imath::Box2i dw = h.dataWindow();
  const size_t width = g.outgoing_bins(), height = g.incident_bins();
  if (dw.min.x != 0 || dw.min.y != 0 || size_t(dw.max.x) + 1 != width || size_t(dw.max.y) + 1 != height) {
    return DataLoss(path + ": data window is not (0,0)-(" + std::to_string(width - 1) + "," +
                    std::to_string(height - 1) + ") as the axes require");
  }

  // Channels.
  std::vector<std::string> fnames, enames;
  WEFT_RETURN_IF_ERROR(GetString(h, path, "weft.value_channels", &s));
  if (!jt::ParseStringArray(s, &fnames) || fnames.size() != nb) {
    return Bad(path, "weft.value_channels", "must be a JSON array of one channel name per band");
  }
  WEFT_RETURN_IF_ERROR(GetString(h, path, "weft.error_channels", &s));
  if (!jt::ParseStringArray(s, &enames) || enames.size() != nb) {
    return Bad(path, "weft.error_channels", "must be a JSON array of one channel name per band");
  }
  std::vector<float> values(width * height * nb), errs(width * height * nb);
  const size_t xs = nb * sizeof(float), ys = width * xs;
  Imf::FrameBuffer fb;
  for (size_t b = 0; b < nb; ++b) {
    for (const std::string* name : {&fnames[b], &enames[b]}) {
      const Imf::Channel* c = h.channels().findChannel(*name);
      if (!c) return DataLoss(path + ": missing channel " + *name);
      if (c->type != Imf::FLOAT || c->xSampling != 1 || c->ySampling != 1) {
        return DataLoss(path + ": channel " + *name + " must be FLOAT, not subsampled");
      }
    }
    fb.insert(fnames[b], Imf::Slice(Imf::FLOAT, (char*)(values.data() + b), xs, ys));
    fb.insert(enames[b], Imf::Slice(Imf::FLOAT, (char*)(errs.data() + b), xs, ys));
  }
  in.setFrameBuffer(fb);
  try {
    in.readPixels(dw.min.y, dw.max.y);
  } catch (const std::exception& e) {
    return DataLoss(path + ": cannot read pixels: " + e.what());
  }
  auto t = TabulatedBrdf::Create(std::move(g), std::move(m), std::move(values), std::move(errs));
  if (!t.ok()) return DataLoss(path + ": " + t.status().message());
  return t;
}

}  // namespace

std::string BrdfChannelName(double wavelength_nm, bool error) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", wavelength_nm);
  std::string wl = buf;
  for (char& c : wl) {
    if (c == '.') c = '_';
  }
  return std::string(error ? "err." : "f.") + wl + "nm";
}

Status WriteBrdfExr(const TabulatedBrdf& brdf, const std::string& path) {
  WEFT_RETURN_IF_ERROR(brdf.Validate());
  try {
    return WriteImpl(brdf, path);
  } catch (const std::exception& e) {
    return Internal(path + ": " + e.what());
  }
}

StatusOr<TabulatedBrdf> ReadBrdfExr(const std::string& path) {
  try {
    return ReadImpl(path);
  } catch (const std::exception& e) {
    return DataLoss(path + ": " + e.what());
  }
}

namespace {

// An OpenEXR input stream over bytes in memory (not owned; they outlive the stream).
class MemoryIStream final : public Imf::IStream {
 public:
  MemoryIStream(const std::string& bytes, const std::string& label)
      : Imf::IStream(label.c_str()), bytes_(bytes) {}
  bool read(char c[], int n) override {
    if (n < 0 || pos_ + static_cast<uint64_t>(n) > bytes_.size()) {
      throw std::runtime_error("unexpected end of data");
    }
    std::memcpy(c, bytes_.data() + pos_, static_cast<size_t>(n));
    pos_ += static_cast<uint64_t>(n);
    return pos_ < bytes_.size();
  }
  uint64_t tellg() override { return pos_; }
  void seekg(uint64_t pos) override { pos_ = pos; }

 private:
  const std::string& bytes_;
  uint64_t pos_ = 0;
};

}  // namespace

StatusOr<TabulatedBrdf> ReadBrdfExrFromMemory(const std::string& bytes, const std::string& label) {
  try {
    if (bytes.size() < 4 || static_cast<unsigned char>(bytes[0]) != 0x76 ||
        static_cast<unsigned char>(bytes[1]) != 0x2f || static_cast<unsigned char>(bytes[2]) != 0x31 ||
        static_cast<unsigned char>(bytes[3]) != 0x01) {
      return InvalidArgument(label, "not an OpenEXR file");
    }
    MemoryIStream stream(bytes, label);
    Imf::InputFile in(stream);
    return ReadFromInput(in, label);
  } catch (const std::exception& e) {
    return DataLoss(label + ": " + e.what());
  }
}

}  // namespace weft
