#include "core/io/exr_brdf.h"

#include <unistd.h>

#include <cfloat>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>
#include <gtest/gtest.h>

#include "core/base/math.h"
#include "core/base/rng.h"

namespace weft {
namespace {

namespace fs = std::filesystem;

fs::path TmpDir() { return fs::temp_directory_path() / ("weft_io_test_" + std::to_string(::getpid())); }

std::string TmpPath(const std::string& name) {
  fs::create_directories(TmpDir());
  return (TmpDir() / name).string();
}

// Removes this process's scratch files at exit.
class CleanTmp : public ::testing::Environment {
 public:
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(TmpDir(), ec);
  }
};
const auto* const kCleanTmp = ::testing::AddGlobalTestEnvironment(new CleanTmp);

// A table with irregular axes, awkward metadata and values that stress bit exactness.
TabulatedBrdf AwkwardTable() {
  BrdfGrid g{*BrdfAxis::Theta({0, 0.1, 0.35, 1.2, 2.0, kPi}), BrdfAxis::UniformPhi(7, -0.2),
             *BrdfAxis::Theta({0, 1.0 / 3.0, 0.9, kPi / 2}), *BrdfAxis::Phi({0.5, 1, 2.5, 4, 0.5 + kTwoPi})};
  BrdfMetadata m;
  m.wavelengths_nm = {400, 450.25, 552.5, 600, 710};
  m.convention = kThreadConvention;
  m.value_units = "1/sr";
  m.job_spec_json = "{\"name\": \"red \\\"cotton\\\"\",\n \"host\": {\"n\": 1.557}, \"note\": \"\xc2\xb5m\ttab\"}";
  m.model_version = "weft 0.1.0 (test)";
  for (size_t i = 0; i < g.incident_bins(); ++i) m.photons_per_incident_bin.push_back(1000003ull * i + (1ull << 40));
  m.error_estimates = {{"energy_weighted_rel_error", 0.0271828182845904}, {"odd \"key\"\\", -1e-300}};
  auto t = TabulatedBrdf::Create(g, m);
  EXPECT_TRUE(t.ok()) << t.status().ToString();
  TabulatedBrdf brdf = std::move(t).value();
  Rng rng(42);
  auto v = brdf.mutable_values();
  auto e = brdf.mutable_stderrs();
  for (size_t i = 0; i < v.size(); ++i) {
    v[i] = static_cast<float>(rng.Uniform() * 3.0);
    e[i] = static_cast<float>(rng.Uniform() * 0.1);
  }
  v[0] = 0.0f;
  v[1] = -0.0f;
  v[2] = 1e-40f;  // subnormal
  v[3] = FLT_MAX;
  v[4] = std::nextafter(1.0f, 2.0f);
  e[5] = FLT_MIN;
  return brdf;
}

TEST(BrdfChannelName, Formats) {
  EXPECT_EQ(BrdfChannelName(550, false), "f.550nm");
  EXPECT_EQ(BrdfChannelName(552.5, true), "err.552_5nm");
}

TEST(ExrBrdf, RoundTripIsBitIdentical) {
  const TabulatedBrdf a = AwkwardTable();
  const std::string path = TmpPath("roundtrip.exr");
  ASSERT_TRUE(WriteBrdfExr(a, path).ok());
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  auto r = ReadBrdfExr(path);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  const TabulatedBrdf& b = *r;
  EXPECT_TRUE(b.grid() == a.grid());  // exact double equality of every edge
  EXPECT_TRUE(b.metadata() == a.metadata()) << b.ToString();
  EXPECT_EQ(b.metadata().job_spec_json, a.metadata().job_spec_json);
  EXPECT_EQ(b.metadata().error_estimates.at("odd \"key\"\\"), -1e-300);
  ASSERT_EQ(b.size(), a.size());
  EXPECT_EQ(std::memcmp(b.values().data(), a.values().data(), a.size() * sizeof(float)), 0);
  EXPECT_EQ(std::memcmp(b.stderrs().data(), a.stderrs().data(), a.size() * sizeof(float)), 0);
  EXPECT_TRUE(std::signbit(b.values()[1]));
  // A second trip writes the same bytes.
  const std::string path2 = TmpPath("roundtrip2.exr");
  ASSERT_TRUE(WriteBrdfExr(b, path2).ok());
  std::ifstream f1(path, std::ios::binary), f2(path2, std::ios::binary);
  const std::string s1((std::istreambuf_iterator<char>(f1)), {}), s2((std::istreambuf_iterator<char>(f2)), {});
  EXPECT_EQ(s1, s2);
}

// The layout a renderer would rely on, read with plain OpenEXR calls and no Weft code.
TEST(ExrBrdf, LayoutReadableWithPlainOpenExr) {
  const TabulatedBrdf a = AwkwardTable();
  const std::string path = TmpPath("layout.exr");
  ASSERT_TRUE(WriteBrdfExr(a, path).ok());
  Imf::InputFile in(path.c_str());
  const Imf::Header& h = in.header();
  const auto& g = a.grid();
  const int width = static_cast<int>(g.theta_out.bins() * g.phi_out.bins());
  const int height = static_cast<int>(g.theta_in.bins() * g.phi_in.bins());
  EXPECT_EQ(h.dataWindow().max.x + 1, width);
  EXPECT_EQ(h.dataWindow().max.y + 1, height);
  EXPECT_EQ(h.typedAttribute<Imf::StringAttribute>("weft.format").value(), "weft-brdf");
  EXPECT_EQ(h.typedAttribute<Imf::StringAttribute>("weft.shape").value(), "[5, 7, 3, 4, 5]");
  EXPECT_EQ(h.typedAttribute<Imf::StringAttribute>("weft.wavelengths_nm").value(),
            "[400, 450.25, 552.5, 600, 710]");
  EXPECT_EQ(h.typedAttribute<Imf::StringAttribute>("weft.theta_out.edges_rad").value().substr(0, 23),
            "[0, 0.33333333333333331");
  std::vector<float> f(width * height), err(width * height);
  Imf::FrameBuffer fb;
  fb.insert("f.552_5nm", Imf::Slice(Imf::FLOAT, (char*)f.data(), sizeof(float), width * sizeof(float)));
  fb.insert("err.552_5nm", Imf::Slice(Imf::FLOAT, (char*)err.data(), sizeof(float), width * sizeof(float)));
  in.setFrameBuffer(fb);
  in.readPixels(0, height - 1);
  const size_t ti = 3, pi = 5, to = 2, po = 1;
  const size_t y = ti * g.phi_in.bins() + pi, x = to * g.phi_out.bins() + po;
  EXPECT_EQ(f[y * width + x], a.value(ti, pi, to, po, 2));
  EXPECT_EQ(err[y * width + x], a.stderr_at(ti, pi, to, po, 2));
}

// h without attribute `name`. (OpenEXR 3.1's Header::erase leaks the attribute, so the header is
// rebuilt instead.)
void Erase(Imf::Header& h, const char* name) {
  Imf::Header out(h.displayWindow(), h.dataWindow());
  for (auto it = h.begin(); it != h.end(); ++it) {
    if (std::string(it.name()) != name) out.insert(it.name(), it.attribute());
  }
  h = out;
}

// Copies a Weft EXR, letting `edit` change the header, to make broken files.
void Rewrite(const std::string& src, const std::string& dst, const std::function<void(Imf::Header&)>& edit) {
  Imf::InputFile in(src.c_str());
  Imf::Header h = in.header();
  const Imath::Box2i dw = h.dataWindow();
  const int w = dw.max.x + 1, ht = dw.max.y + 1;
  std::vector<std::vector<float>> data;
  Imf::FrameBuffer fb;
  for (auto it = h.channels().begin(); it != h.channels().end(); ++it) {
    data.emplace_back(size_t(w) * ht);
    fb.insert(it.name(), Imf::Slice(Imf::FLOAT, (char*)data.back().data(), sizeof(float), w * sizeof(float)));
  }
  in.setFrameBuffer(fb);
  in.readPixels(0, ht - 1);
  edit(h);
  Imf::OutputFile out(dst.c_str(), h);
  out.setFrameBuffer(fb);
  out.writePixels(ht);
}

class ExrBrdfBadFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    good_ = TmpPath("good.exr");
    ASSERT_TRUE(WriteBrdfExr(AwkwardTable(), good_).ok());
  }
  Status ReadEdited(const std::function<void(Imf::Header&)>& edit) {
    const std::string p = TmpPath("edited.exr");
    Rewrite(good_, p, edit);
    return ReadBrdfExr(p).status();
  }
  std::string good_;
};

TEST_F(ExrBrdfBadFiles, UneditedCopyReads) { EXPECT_TRUE(ReadEdited([](Imf::Header&) {}).ok()); }

TEST_F(ExrBrdfBadFiles, MissingFile) {
  const Status s = ReadBrdfExr(TmpPath("does_not_exist.exr")).status();
  EXPECT_EQ(s.code(), StatusCode::kNotFound) << s.ToString();
}

TEST_F(ExrBrdfBadFiles, NotAnExr) {
  const std::string p = TmpPath("text.exr");
  std::ofstream(p) << "{\"this\": \"is json, not exr\"}\n";
  const Status s = ReadBrdfExr(p).status();
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << s.ToString();
  EXPECT_NE(s.message().find("not an OpenEXR file"), std::string::npos) << s.ToString();
}

TEST_F(ExrBrdfBadFiles, ExrThatIsNotOurs) {
  const Status s = ReadEdited([](Imf::Header& h) { Erase(h, "weft.format"); });
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << s.ToString();
  EXPECT_NE(s.message().find("not a Weft BRDF file"), std::string::npos) << s.ToString();
  const Status s2 = ReadEdited([](Imf::Header& h) { h.insert("weft.format", Imf::StringAttribute("other")); });
  EXPECT_EQ(s2.code(), StatusCode::kInvalidArgument) << s2.ToString();
}

TEST_F(ExrBrdfBadFiles, MissingOrBrokenAttributes) {
  for (const char* name : {"weft.convention", "weft.theta_in.edges_rad", "weft.phi_out.edges_rad", "weft.shape",
                           "weft.wavelengths_nm", "weft.job_spec", "weft.model_version", "weft.photons_total",
                           "weft.photons_per_incident_bin", "weft.error_estimates", "weft.value_channels",
                           "weft.error_channels", "weft.value_units", "weft.format_version"}) {
    const Status s = ReadEdited([name](Imf::Header& h) { Erase(h, name); });
    EXPECT_EQ(s.code(), StatusCode::kDataLoss) << name << ": " << s.ToString();
    EXPECT_NE(s.message().find(name), std::string::npos) << s.ToString();
  }
  auto set = [this](const char* name, const std::string& v) {
    return ReadEdited([&](Imf::Header& h) { h.insert(name, Imf::StringAttribute(v)); });
  };
  EXPECT_EQ(set("weft.theta_in.edges_rad", "[0, 1, 0.5]").code(), StatusCode::kDataLoss);
  EXPECT_EQ(set("weft.theta_in.edges_rad", "[0, 1, 2").code(), StatusCode::kDataLoss);
  EXPECT_EQ(set("weft.phi_in.edges_rad", "[0, 1, 6]").code(), StatusCode::kDataLoss);
  EXPECT_EQ(set("weft.shape", "[5, 7, 3, 4, 4]").code(), StatusCode::kDataLoss);
  EXPECT_EQ(set("weft.photons_total", "12").code(), StatusCode::kDataLoss);
  EXPECT_EQ(set("weft.photons_per_incident_bin", "[1, 2]").code(), StatusCode::kDataLoss);
  EXPECT_EQ(set("weft.wavelengths_nm", "[400, 450]").code(), StatusCode::kDataLoss);
  EXPECT_EQ(set("weft.error_estimates", "{\"a\": 1, \"a\": 2}").code(), StatusCode::kDataLoss);
  EXPECT_EQ(set("weft.value_channels", "[\"f.400nm\", \"f.450_25nm\", \"f.552_5nm\", \"f.600nm\", \"f.711nm\"]").code(),
            StatusCode::kDataLoss);
  // A wrong attribute type.
  const Status t = ReadEdited([](Imf::Header& h) { Erase(h, "weft.convention");
    h.insert("weft.convention", Imf::IntAttribute(3)); });
  EXPECT_EQ(t.code(), StatusCode::kDataLoss);
  EXPECT_NE(t.message().find("must be a string"), std::string::npos) << t.ToString();
  const Status v = ReadEdited([](Imf::Header& h) { h.insert("weft.format_version", Imf::IntAttribute(2)); });
  EXPECT_EQ(v.code(), StatusCode::kFailedPrecondition) << v.ToString();
}

TEST_F(ExrBrdfBadFiles, TruncatedFile) {
  std::ifstream in(good_, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  const std::string p = TmpPath("truncated.exr");
  std::ofstream(p, std::ios::binary).write(bytes.data(), bytes.size() * 2 / 3);
  const Status s = ReadBrdfExr(p).status();
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.code(), StatusCode::kDataLoss) << s.ToString();
}

// A 5-degree thread grid: 2592 incident bins, so the per-bin photon list is a ~30 kB attribute.
TEST(ExrBrdf, FiveDegreeGridRoundTrip) {
  BrdfMetadata m;
  m.wavelengths_nm = {550};
  m.convention = kThreadConvention;
  const BrdfGrid g = BrdfGrid::ThreadGrid(18, 72);
  for (size_t i = 0; i < g.incident_bins(); ++i) m.photons_per_incident_bin.push_back(123456789012ull + i);
  m.job_spec_json = std::string(100000, 'x');  // a long job spec
  auto t = TabulatedBrdf::Create(g, m);
  ASSERT_TRUE(t.ok());
  Rng rng(5);
  for (float& v : t->mutable_values()) v = static_cast<float>(rng.Uniform());
  const std::string p = TmpPath("five_degree.exr");
  ASSERT_TRUE(WriteBrdfExr(*t, p).ok());
  auto r = ReadBrdfExr(p);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_TRUE(r->metadata() == t->metadata());
  EXPECT_EQ(std::memcmp(r->values().data(), t->values().data(), t->size() * sizeof(float)), 0);
}

TEST(ExrBrdf, WriteRejectsInvalidTable) {
  TabulatedBrdf t = AwkwardTable();
  t.mutable_values()[10] = NAN;
  const std::string p = TmpPath("invalid.exr");
  const Status s = WriteBrdfExr(t, p);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << s.ToString();
  EXPECT_FALSE(fs::exists(p));
  EXPECT_EQ(WriteBrdfExr(AwkwardTable(), "/nonexistent_dir/x.exr").code(), StatusCode::kUnavailable);
}

}  // namespace
}  // namespace weft
