// weft_render_example: what a renderer does with Weft. It gets a BRDF table (from an EXR file, or
// by submitting a job spec to weftd through weft::Client: an identical earlier job is answered by
// the server's cache at once), then renders a small scene with Embree: a cloth-covered seat (a box)
// on a grey floor, lit by one point light and a dim uniform sky, and writes DIR/scene.exr (linear
// sRGB) and DIR/scene.png (tone-mapped sRGB).
//
// Shading: at a cloth hit the table's local frame is z = the surface normal, x = a tangent (the
// thread / warp direction, along world x on the top and the front, along world z on the sides).
// Direct light: f(wi, wo) in RGB (RenderBrdf::EvalRgb) * I cos(theta_i) / d^2 with a shadow ray.
// Sky: one RenderBrdf::Sample(wo, u) per pixel sample, weight f |cos| / pdf, with a shadow ray. The
// floor is Lambertian (albedo 0.4). The usual input is a fabric job (examples/fabric-red-cotton.json):
// weftd computes (or takes from its cache) the yarns' thread tables and the fabric BSDF, and the
// fabric table (fabric frame z = normal, x = warp) shades the cloth; its transmission hemisphere is
// not used by this opaque-seat scene. A thread table (weft.thread.exit_frame.v1) also works, as a
// surface BRDF of parallel threads. Without a server, --exr takes a table computed in process
// (`weft run SPEC.json --out DIR` writes DIR/brdf.exr).
//
//   weft_render_example --exr FILE.exr --out DIR
//   weft_render_example --spec SPEC.json [--server HOST:PORT] [--rays N] [--photons N] --out DIR
//                       (WEFT_SERVER also works; --rays / --photons override a fabric job's
//                       rays_per_cell / thread_accuracy.photons)
//   [--width 320] [--height 240] [--spp 16]
#include <embree3/rtcore.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "client/lib/client.h"
#include "core/base/rng.h"
#include "core/io/exr_brdf.h"
#include "core/io/png_image.h"
#include "core/render/render_brdf.h"
#include "core/scene/embree_handles.h"
#include "proto/convert/job_convert.h"

namespace {

using weft::Vec3;
constexpr double kPi = 3.14159265358979323846;

using weft::Cross;
using weft::Dot;
Vec3 Sub(Vec3 a, Vec3 b) { return a - b; }
Vec3 Add(Vec3 a, Vec3 b) { return a + b; }
Vec3 Mul(Vec3 a, double s) { return a * s; }
Vec3 Norm(Vec3 a) { return weft::Normalize(a); }

struct Mesh {
  std::vector<float> v;      // xyz
  std::vector<unsigned> i;   // triangles
  void Quad(Vec3 a, Vec3 b, Vec3 c, Vec3 d) {
    const unsigned base = static_cast<unsigned>(v.size() / 3);
    for (Vec3 p : {a, b, c, d}) v.insert(v.end(), {float(p.x), float(p.y), float(p.z)});
    i.insert(i.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
  }
};

unsigned AddMesh(RTCDevice dev, RTCScene scene, const Mesh& m) {
  RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                         3 * sizeof(float), m.v.size() / 3));
  std::copy(m.v.begin(), m.v.end(), vb);
  auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                            3 * sizeof(unsigned), m.i.size() / 3));
  std::copy(m.i.begin(), m.i.end(), ib);
  rtcCommitGeometry(g);
  const unsigned id = rtcAttachGeometry(scene, g);
  rtcReleaseGeometry(g);
  return id;
}

bool Occluded(RTCScene scene, Vec3 o, Vec3 d, double tfar) {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay r{};
  r.org_x = float(o.x), r.org_y = float(o.y), r.org_z = float(o.z);
  r.dir_x = float(d.x), r.dir_y = float(d.y), r.dir_z = float(d.z);
  r.tnear = 1e-3f, r.tfar = float(tfar), r.mask = 0xffffffffu;
  rtcOccluded1(scene, &ctx, &r);
  return r.tfar < 0;
}

std::string Flag(int argc, char** argv, const std::string& name, const std::string& def = "") {
  for (int i = 1; i + 1 < argc; ++i) {
    if (argv[i] == "--" + name) return argv[i + 1];
  }
  return def;
}

weft::StatusOr<weft::TabulatedBrdf> TableFromServer(const std::string& spec_path, const std::string& server,
                                                    uint64_t rays, uint64_t photons) {
  std::ifstream in(spec_path);
  if (!in) return weft::NotFound(spec_path + ": cannot read the job spec");
  std::stringstream buf;
  buf << in.rdbuf();
  // A thread or a fabric job (a bare FabricJobSpec is sent as JobSpec.fabric).
  auto spec = weft::convert::ParseAnyJobSpecJson(buf.str());
  if (!spec.ok()) return spec.status();
  if (spec->has_fabric() && rays > 0) spec->mutable_fabric()->set_rays_per_cell(rays);
  if (spec->has_fabric() && photons > 0) spec->mutable_fabric()->mutable_thread_accuracy()->set_photons(photons);
  if (spec->has_thread() && photons > 0) spec->mutable_accuracy()->set_photons(photons);
  weft::ClientOptions o;
  o.address = server;
  weft::Client client(o);
  auto job = client.Submit(*spec);
  if (!job.ok()) return job.status();
  std::fprintf(stderr, "%s %s\n", job->name().c_str(), job->cache_hit() ? "(from the cache)" : "submitted");
  auto done = client.Watch(job->name(), [](const weft::v1::JobEvent& ev) {
    const auto& p = ev.job().progress();
    if (!ev.heartbeat()) {
      std::fprintf(stderr, "  %llu/%llu photons, tasks %d/%d\n", static_cast<unsigned long long>(p.photons_traced()),
                   static_cast<unsigned long long>(p.photons_planned()), p.tasks_done(), p.tasks_total());
    }
    return true;
  });
  if (!done.ok()) return done.status();
  if (done->state() != weft::v1::Job::SUCCEEDED) {
    return weft::Status(weft::StatusCode::kFailedPrecondition, job->name() + " did not succeed: " + done->error());
  }
  return client.FetchBrdf(job->name());
}

}  // namespace

int main(int argc, char** argv) {
  const std::string exr = Flag(argc, argv, "exr"), spec = Flag(argc, argv, "spec"), out = Flag(argc, argv, "out");
  const char* env = std::getenv("WEFT_SERVER");
  const std::string server = Flag(argc, argv, "server", env && *env ? env : "127.0.0.1:50051");
  const int W = std::atoi(Flag(argc, argv, "width", "320").c_str());
  const int H = std::atoi(Flag(argc, argv, "height", "240").c_str());
  const int spp = std::atoi(Flag(argc, argv, "spp", "16").c_str());
  if (out.empty() || (exr.empty() == spec.empty()) || W < 8 || H < 8 || spp < 1) {
    std::fprintf(stderr,
                 "usage: weft_render_example (--exr FILE.exr | --spec SPEC.json [--server HOST:PORT] [--rays N]\n"
                 "                           [--photons N]) --out DIR\n"
                 "                           [--width 320] [--height 240] [--spp 16]\n");
    return 2;
  }
  const uint64_t rays = std::strtoull(Flag(argc, argv, "rays", "0").c_str(), nullptr, 10);
  const uint64_t photons = std::strtoull(Flag(argc, argv, "photons", "0").c_str(), nullptr, 10);
  auto table = exr.empty() ? TableFromServer(spec, server, rays, photons) : weft::ReadBrdfExr(exr);
  if (!table.ok()) {
    std::fprintf(stderr, "weft_render_example: %s\n", table.status().ToString().c_str());
    return table.status().code() == weft::StatusCode::kUnavailable ? 4 : 1;
  }
  auto brdf = weft::render::RenderBrdf::FromTable(std::move(*table));
  if (!brdf.ok()) {
    std::fprintf(stderr, "weft_render_example: %s\n", brdf.status().ToString().c_str());
    return 1;
  }

  // Scene: floor y = 0; seat box [-1, 1] x [0, 0.9] x [-0.8, 0.8] (y up).
  auto device = weft::EmbreeDevice::Create("threads=2");
  if (!device.ok()) {
    std::fprintf(stderr, "weft_render_example: %s\n", device.status().ToString().c_str());
    return 1;
  }
  RTCDevice dev = (*device)->get();
  weft::EmbreeSceneHandle scene(rtcNewScene(dev));
  Mesh seat, floor;
  const double x0 = -1, x1 = 1, y0 = 0, y1 = 0.9, z0 = -0.8, z1 = 0.8;
  seat.Quad({x0, y1, z0}, {x0, y1, z1}, {x1, y1, z1}, {x1, y1, z0});  // top
  seat.Quad({x0, y0, z1}, {x1, y0, z1}, {x1, y1, z1}, {x0, y1, z1});  // front
  seat.Quad({x1, y0, z0}, {x0, y0, z0}, {x0, y1, z0}, {x1, y1, z0});  // back
  seat.Quad({x0, y0, z0}, {x0, y0, z1}, {x0, y1, z1}, {x0, y1, z0});  // left
  seat.Quad({x1, y0, z1}, {x1, y0, z0}, {x1, y1, z0}, {x1, y1, z1});  // right
  floor.Quad({-20, 0, -20}, {-20, 0, 20}, {20, 0, 20}, {20, 0, -20});
  const unsigned seat_id = AddMesh(dev, scene.get(), seat);
  AddMesh(dev, scene.get(), floor);
  rtcCommitScene(scene.get());
  if ((*device)->error_count() > 0) {
    std::fprintf(stderr, "weft_render_example: embree: %s\n", (*device)->TakeError().c_str());
    return 1;
  }

  const Vec3 eye(2.6, 2.0, 3.4), target(0, 0.5, 0), light(2.5, 4.0, 2.0);
  const double light_power = 150.0, sky = 0.1, floor_albedo = 0.4;
  const Vec3 fwd = Norm(Sub(target, eye)), right = Norm(Cross(fwd, Vec3(0, 1, 0))), up = Cross(right, fwd);
  const double tan_half = std::tan(0.5 * 40.0 * kPi / 180.0), aspect = double(W) / H;

  weft::ImageF img;
  img.width = W, img.height = H;
  img.rgb.assign(size_t(W) * H * 3, 0.0f);
  std::atomic<int> next_row{0};
  auto worker = [&] {
    for (int y; (y = next_row++) < H;) {
      for (int x = 0; x < W; ++x) {
        weft::Rng rng(2026, uint64_t(y) * W + x, 0);
        double acc[3] = {0, 0, 0};
        for (int s = 0; s < spp; ++s) {
          const double px = (2 * (x + rng.Uniform()) / W - 1) * tan_half * aspect;
          const double py = (1 - 2 * (y + rng.Uniform()) / H) * tan_half;
          const Vec3 d = Norm(Add(fwd, Add(Mul(right, px), Mul(up, py))));
          RTCIntersectContext ctx;
          rtcInitIntersectContext(&ctx);
          RTCRayHit rh{};
          rh.ray.org_x = float(eye.x), rh.ray.org_y = float(eye.y), rh.ray.org_z = float(eye.z);
          rh.ray.dir_x = float(d.x), rh.ray.dir_y = float(d.y), rh.ray.dir_z = float(d.z);
          rh.ray.tnear = 0, rh.ray.tfar = 1e30f, rh.ray.mask = 0xffffffffu;
          rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
          rtcIntersect1(scene.get(), &ctx, &rh);
          if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) {
            for (double& a : acc) a += sky;
            continue;
          }
          const Vec3 p = Add(eye, Mul(d, rh.ray.tfar));
          Vec3 n = Norm(Vec3(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z));
          if (Dot(n, d) > 0) n = Mul(n, -1);
          const Vec3 wo_w = Mul(d, -1);
          const Vec3 to_l = Sub(light, p);
          const double dist2 = Dot(to_l, to_l);
          const Vec3 wl = Mul(to_l, 1 / std::sqrt(dist2));
          const double cos_l = Dot(wl, n);
          const bool lit = cos_l > 0 && !Occluded(scene.get(), p, wl, std::sqrt(dist2));
          if (rh.hit.geomID == seat_id) {
            // Table frame: z = n, x = thread direction, y = z x x.
            const Vec3 t = std::fabs(n.x) > 0.5 ? Vec3(0, 0, 1) : Vec3(1, 0, 0);
            const Vec3 b = Cross(n, t);
            auto local = [&](Vec3 w) { return Vec3(Dot(w, t), Dot(w, b), Dot(w, n)); };
            const Vec3 wo = local(wo_w);
            if (lit) {
              const weft::Rgb f = brdf->EvalRgb(local(wl), wo);
              const double e = light_power / (4 * kPi * dist2) * cos_l;
              acc[0] += f.r * e, acc[1] += f.g * e, acc[2] += f.b * e;
            }
            if (auto smp = brdf->Sample(wo, {rng.Uniform(), rng.Uniform()}); smp && smp->wi.z > 0) {
              const Vec3 wi_w = Add(Add(Mul(t, smp->wi.x), Mul(b, smp->wi.y)), Mul(n, smp->wi.z));
              if (!Occluded(scene.get(), p, wi_w, 1e30)) {
                const weft::Rgb f = brdf->EvalRgb(smp->wi, wo);
                const double wgt = sky * smp->wi.z / smp->pdf;
                acc[0] += f.r * wgt, acc[1] += f.g * wgt, acc[2] += f.b * wgt;
              }
            }
          } else {
            double e = lit ? floor_albedo / kPi * light_power / (4 * kPi * dist2) * cos_l : 0.0;
            // Sky on the floor: cosine-weighted direction, weight = albedo * sky.
            const double r1 = rng.Uniform(), r2 = rng.Uniform(), rr = std::sqrt(r1), ph = 2 * kPi * r2;
            const Vec3 t = Norm(Cross(n, std::fabs(n.x) > 0.5 ? Vec3(0, 1, 0) : Vec3(1, 0, 0))), bb = Cross(n, t);
            const Vec3 wi_w = Add(Add(Mul(t, rr * std::cos(ph)), Mul(bb, rr * std::sin(ph))), Mul(n, std::sqrt(1 - r1)));
            if (!Occluded(scene.get(), p, wi_w, 1e30)) e += floor_albedo * sky;
            for (double& a : acc) a += e;
          }
        }
        for (int c = 0; c < 3; ++c) img.rgb[(size_t(y) * W + x) * 3 + c] = float(std::max(0.0, acc[c] / spp));
      }
    }
  };
  std::thread t1(worker), t2(worker);
  t1.join(), t2.join();

  std::filesystem::create_directories(out);
  auto s1 = weft::WriteExrRgb(img, out + "/scene.exr");
  weft::ToneMap tone;
  tone.op = weft::ToneMap::Op::kReinhard;
  tone.exposure = 2.5;
  auto s2 = weft::WritePngSrgb(img, out + "/scene.png", tone);
  if (!s1.ok() || !s2.ok()) {
    std::fprintf(stderr, "weft_render_example: %s\n", (s1.ok() ? s2 : s1).ToString().c_str());
    return 5;
  }
  std::printf("wrote %s/scene.exr and %s/scene.png (%dx%d, %d spp)\n", out.c_str(), out.c_str(), W, H, spp);
  return 0;
}
