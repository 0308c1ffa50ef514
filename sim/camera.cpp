#include "sim/camera.hpp"

#include <embree3/rtcore.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "sim/random.hpp"

namespace semexp::sim {

struct Camera::Impl {
  RTCDevice device = nullptr;
  RTCScene rtc_scene = nullptr;
  std::vector<uint8_t> face_invalid;    // 1 for faces whose depth is invalid by class or name
  std::vector<Eigen::Vector3f> rays_C;  // per pixel, z = 1

  ~Impl() {
    if (rtc_scene) rtcReleaseScene(rtc_scene);
    if (device) rtcReleaseDevice(device);
  }
};

namespace {

// The per-pixel result of tracing, before shading.
struct Hit {
  float t;
  float u, v;
  uint32_t prim;
};

// Closest point to p on triangle (a, b, c), by the Voronoi region of p (Ericson, Real-Time
// Collision Detection, 5.1.5).
Eigen::Vector3f closest_on_triangle(const Eigen::Vector3f& p, const Eigen::Vector3f& a,
                                    const Eigen::Vector3f& b, const Eigen::Vector3f& c) {
  const Eigen::Vector3f ab = b - a, ac = c - a, ap = p - a;
  const float d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3f bp = p - b;
  const float d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const Eigen::Vector3f cp = p - c;
  const float d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  }
  const float denom = 1.0f / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

struct PointQueryData {
  const Scene* scene;
  float best;
};

bool point_query_callback(RTCPointQueryFunctionArguments* args) {
  auto* data = static_cast<PointQueryData*>(args->userPtr);
  const auto& f = data->scene->faces()[args->primID];
  const auto& v = data->scene->vertices();
  const Eigen::Vector3f p(args->query->x, args->query->y, args->query->z);
  const float d = (closest_on_triangle(p, v[f[0]], v[f[1]], v[f[2]]) - p).norm();
  if (d < data->best) {
    data->best = d;
    args->query->radius = d;
    return true;
  }
  return false;
}

// Packet types and entry points of width N.
template <int N>
struct Packet;
template <>
struct Packet<4> {
  using RayHit = RTCRayHit4;
  static constexpr int kW = 2, kH = 2;
  static void intersect(const int* valid, RTCScene s, RTCIntersectContext* c, RayHit* r) {
    rtcIntersect4(valid, s, c, r);
  }
};
template <>
struct Packet<8> {
  using RayHit = RTCRayHit8;
  static constexpr int kW = 4, kH = 2;
  static void intersect(const int* valid, RTCScene s, RTCIntersectContext* c, RayHit* r) {
    rtcIntersect8(valid, s, c, r);
  }
};
template <>
struct Packet<16> {
  using RayHit = RTCRayHit16;
  static constexpr int kW = 4, kH = 4;
  static void intersect(const int* valid, RTCScene s, RTCIntersectContext* c, RayHit* r) {
    rtcIntersect16(valid, s, c, r);
  }
};

// Traces every pixel in packets of N rays (tiles of kW x kH pixels) and calls
// shade(pixel, hit) for each pixel with a hit, while the packet is hot in the cache.
template <int N, typename Shade>
void trace_packets(RTCScene scene, const CameraConfig& cfg,
                   const std::vector<Eigen::Vector3f>& rays_C, const Eigen::Isometry3f& T_WC,
                   Shade&& shade) {
  using P = Packet<N>;
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  const Eigen::Matrix3f R = T_WC.linear();
  const Eigen::Vector3f o = T_WC.translation();
  alignas(64) typename P::RayHit rh;
  alignas(64) int valid[N];
  int pix[N];
  for (int y0 = 0; y0 < cfg.height; y0 += P::kH) {
    for (int x0 = 0; x0 < cfg.width; x0 += P::kW) {
      for (int k = 0; k < N; ++k) {
        const int x = x0 + k % P::kW, y = y0 + k / P::kW;
        const bool in = x < cfg.width && y < cfg.height;
        valid[k] = in ? -1 : 0;
        pix[k] = in ? y * cfg.width + x : -1;
        const Eigen::Vector3f d =
            in ? Eigen::Vector3f(R * rays_C[size_t(pix[k])]) : Eigen::Vector3f(0, 0, 1);
        rh.ray.org_x[k] = o.x();
        rh.ray.org_y[k] = o.y();
        rh.ray.org_z[k] = o.z();
        rh.ray.dir_x[k] = d.x();
        rh.ray.dir_y[k] = d.y();
        rh.ray.dir_z[k] = d.z();
        rh.ray.tnear[k] = 0.0f;
        rh.ray.tfar[k] = std::numeric_limits<float>::infinity();
        rh.ray.time[k] = 0.0f;
        rh.ray.mask[k] = 0xFFFFFFFFu;
        rh.ray.id[k] = unsigned(k);
        rh.ray.flags[k] = 0;
        rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
      }
      P::intersect(valid, scene, &ctx, &rh);
      for (int k = 0; k < N; ++k) {
        if (pix[k] < 0 || rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) continue;
        shade(size_t(pix[k]), Hit{rh.ray.tfar[k], rh.hit.u[k], rh.hit.v[k], rh.hit.primID[k]});
      }
    }
  }
}

// The baseline: one rtcIntersect1 per pixel.
template <typename Shade>
void trace_single(RTCScene scene, const CameraConfig& cfg,
                  const std::vector<Eigen::Vector3f>& rays_C, const Eigen::Isometry3f& T_WC,
                  Shade&& shade) {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  const Eigen::Matrix3f R = T_WC.linear();
  const Eigen::Vector3f o = T_WC.translation();
  for (size_t i = 0; i < size_t(cfg.width) * size_t(cfg.height); ++i) {
    RTCRayHit rh;
    const Eigen::Vector3f d = R * rays_C[i];
    rh.ray.org_x = o.x();
    rh.ray.org_y = o.y();
    rh.ray.org_z = o.z();
    rh.ray.dir_x = d.x();
    rh.ray.dir_y = d.y();
    rh.ray.dir_z = d.z();
    rh.ray.tnear = 0.0f;
    rh.ray.tfar = std::numeric_limits<float>::infinity();
    rh.ray.time = 0.0f;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.ray.id = 0;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene, &ctx, &rh);
    if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
      shade(i, Hit{rh.ray.tfar, rh.hit.u, rh.hit.v, rh.hit.primID});
    }
  }
}

}  // namespace

Status CameraConfig::validate() const {
  auto bad = [](const std::string& field, const std::string& why) {
    return Status(ErrorCode::kInvalidArgument, "CameraConfig." + field + ": " + why);
  };
  if (width <= 0 || width > 4096) return bad("width", "must be in [1, 4096]");
  if (height <= 0 || height > 4096) return bad("height", "must be in [1, 4096]");
  if (!(fx > 0) || !std::isfinite(fx)) return bad("fx", "must be positive");
  if (!(fy > 0) || !std::isfinite(fy)) return bad("fy", "must be positive");
  if (!std::isfinite(cx)) return bad("cx", "must be finite");
  if (!std::isfinite(cy)) return bad("cy", "must be finite");
  if (!(d_min >= 0) || !std::isfinite(d_min)) return bad("d_min", "must be >= 0");
  if (!(d_max > d_min) || !std::isfinite(d_max)) return bad("d_max", "must exceed d_min");
  if (!(sigma_min >= 0)) return bad("sigma_min", "must be >= 0");
  if (!(sigma_max >= sigma_min) || !std::isfinite(sigma_max)) {
    return bad("sigma_max", "must be >= sigma_min and finite");
  }
  if (!(sigma_scale >= 0) || !std::isfinite(sigma_scale)) return bad("sigma_scale", "must be >= 0");
  if (!(dropout >= 0 && dropout <= 1)) return bad("dropout", "must be in [0, 1]");
  if (packet_size != 0 && packet_size != 1 && packet_size != 4 && packet_size != 8 &&
      packet_size != 16) {
    return bad("packet_size", "must be 0 (auto), 1, 4, 8 or 16");
  }
  return Status::ok();
}

Result<std::unique_ptr<Camera>> Camera::create(const Scene& scene, const CameraConfig& config) {
  if (Status s = config.validate(); !s) return s;
  if (scene.faces().empty()) return Status(ErrorCode::kInvalidArgument, "Camera: empty scene");
  std::unique_ptr<Camera> cam(new Camera());
  cam->scene_ = &scene;
  cam->config_ = config;
  cam->impl_ = std::make_unique<Impl>();
  Impl& im = *cam->impl_;
  // One build and trace thread, so results and timings do not depend on the machine's load.
  im.device = rtcNewDevice("threads=1");
  if (!im.device) {
    return Status(ErrorCode::kInternal, "Camera: rtcNewDevice failed (error " +
                                            std::to_string(int(rtcGetDeviceError(nullptr))) + ")");
  }
  const auto t0 = std::chrono::steady_clock::now();
  RTCGeometry geom = rtcNewGeometry(im.device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0,
                                                         RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                         scene.vertices().size()));
  auto* ib = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0,
                                                            RTC_FORMAT_UINT3, 3 * sizeof(uint32_t),
                                                            scene.faces().size()));
  if (!vb || !ib) {
    rtcReleaseGeometry(geom);
    return Status(ErrorCode::kInternal, "Camera: Embree buffer allocation failed");
  }
  for (size_t i = 0; i < scene.vertices().size(); ++i) {
    vb[3 * i] = scene.vertices()[i].x();
    vb[3 * i + 1] = scene.vertices()[i].y();
    vb[3 * i + 2] = scene.vertices()[i].z();
  }
  for (size_t i = 0; i < scene.faces().size(); ++i) {
    for (int k = 0; k < 3; ++k) ib[3 * i + size_t(k)] = scene.faces()[i][size_t(k)];
  }
  rtcCommitGeometry(geom);
  im.rtc_scene = rtcNewScene(im.device);
  rtcAttachGeometry(im.rtc_scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(im.rtc_scene);
  const auto t1 = std::chrono::steady_clock::now();
  cam->bvh_build_ms_ = std::chrono::duration<double, std::milli>(t1 - t0).count();
  if (rtcGetDeviceError(im.device) != RTC_ERROR_NONE) {
    return Status(ErrorCode::kInternal, "Camera: Embree BVH build failed");
  }

  // Packet width: the widest one this Embree build supports natively on this CPU.
  auto supported = [&](int n) {
    if (n == 1) return true;
    const RTCDeviceProperty prop = n == 16  ? RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED
                                   : n == 8 ? RTC_DEVICE_PROPERTY_NATIVE_RAY8_SUPPORTED
                                            : RTC_DEVICE_PROPERTY_NATIVE_RAY4_SUPPORTED;
    return rtcGetDeviceProperty(im.device, prop) != 0;
  };
  if (config.packet_size == 0) {
    cam->packet_ = supported(16) ? 16 : supported(8) ? 8 : supported(4) ? 4 : 1;
  } else {
    // A forced width Embree cannot run natively falls back to single rays.
    cam->packet_ = supported(config.packet_size) ? config.packet_size : 1;
  }

  im.face_invalid.assign(scene.faces().size(), 0);
  for (size_t f = 0; f < scene.faces().size(); ++f) {
    const Instance* inst = scene.instance(scene.face_instance()[f]);
    if (!inst) continue;
    bool invalid = std::find(config.invalid_classes.begin(), config.invalid_classes.end(),
                             inst->class_name) != config.invalid_classes.end();
    for (const auto& p : config.invalid_name_patterns) {
      if (!p.empty() && inst->name.find(p) != std::string::npos) invalid = true;
    }
    im.face_invalid[f] = invalid ? 1 : 0;
  }
  im.rays_C.resize(size_t(config.width) * size_t(config.height));
  for (int y = 0; y < config.height; ++y) {
    for (int x = 0; x < config.width; ++x) {
      im.rays_C[size_t(y) * size_t(config.width) + size_t(x)] = Eigen::Vector3f(
          (float(x) - config.cx) / config.fx, (float(y) - config.cy) / config.fy, 1.0f);
    }
  }
  return cam;
}

Camera::~Camera() = default;

Frame Camera::render(const Eigen::Isometry3f& T_WC, uint64_t seed, uint64_t frame_index) const {
  const CameraConfig& c = config_;
  const size_t n = size_t(c.width) * size_t(c.height);
  Frame fr;
  fr.width = c.width;
  fr.height = c.height;
  fr.rgb.assign(3 * n, 0);
  fr.depth.assign(n, 0.0f);
  fr.instance.assign(n, kNoInstance);
  fr.valid.assign(n, 0);
  const auto& faces = scene_->faces();
  const auto& colors = scene_->vertex_colors();
  const auto& face_instance = scene_->face_instance();
  const uint8_t* face_invalid = impl_->face_invalid.data();
  // Every draw is a function of (seed, frame, pixel), so the order pixels are shaded in (tile
  // by tile) does not matter. Box-Muller yields two normals per word: pixels 2k and 2k+1 share
  // one; all are drawn up front, in one pass.
  const uint64_t noise_key = frame_key(seed, frame_index, RandomStream::kDepthNoise);
  const uint64_t dropout_key = frame_key(seed, frame_index, RandomStream::kDropout);
  uint8_t* rgb = fr.rgb.data();
  float* depth = fr.depth.data();
  uint32_t* instance = fr.instance.data();
  uint8_t* valid = fr.valid.data();
  std::vector<float> normals;
  if (c.noise) {
    normals.resize(n + 1);
    fill_normal_pairs(noise_key, (n + 1) / 2, normals.data());
  }
  auto shade = [&](size_t i, const Hit& h) {
    const auto& f = faces[h.prim];
    const float w0 = 1.0f - h.u - h.v;
    const auto& c0 = colors[f[0]];
    const auto& c1 = colors[f[1]];
    const auto& c2 = colors[f[2]];
    for (size_t k = 0; k < 3; ++k) {
      const float v = w0 * float(c0[k]) + h.u * float(c1[k]) + h.v * float(c2[k]) + 0.5f;
      rgb[3 * i + k] = uint8_t(std::clamp(v, 0.0f, 255.0f));
    }
    instance[i] = face_instance[h.prim];
    // Rays have z = 1 in C, so Embree's hit distance is the planar depth z.
    float z = h.t;
    if (z < c.d_min || z > c.d_max || face_invalid[h.prim]) return;
    if (c.dropout > 0.0f && uniform_open0(item_bits(dropout_key, i)) <= double(c.dropout)) {
      return;
    }
    if (c.noise) {
      z += c.sigma(z) * normals[i];
      if (!(z > 0.0f)) return;
    }
    depth[i] = z;
    valid[i] = 1;
  };
  switch (packet_) {
    case 16:
      trace_packets<16>(impl_->rtc_scene, c, impl_->rays_C, T_WC, shade);
      break;
    case 8:
      trace_packets<8>(impl_->rtc_scene, c, impl_->rays_C, T_WC, shade);
      break;
    case 4:
      trace_packets<4>(impl_->rtc_scene, c, impl_->rays_C, T_WC, shade);
      break;
    default:
      trace_single(impl_->rtc_scene, c, impl_->rays_C, T_WC, shade);
  }
  return fr;
}

std::optional<float> Camera::raycast(const Eigen::Vector3f& origin_W, const Eigen::Vector3f& dir_W,
                                     float max_dist) const {
  if (!origin_W.allFinite() || !dir_W.allFinite() || dir_W.squaredNorm() == 0.0f ||
      !(max_dist > 0)) {
    return std::nullopt;
  }
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  rh.ray.org_x = origin_W.x();
  rh.ray.org_y = origin_W.y();
  rh.ray.org_z = origin_W.z();
  rh.ray.dir_x = dir_W.x();
  rh.ray.dir_y = dir_W.y();
  rh.ray.dir_z = dir_W.z();
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = max_dist;
  rh.ray.time = 0.0f;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->rtc_scene, &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
  return rh.ray.tfar;
}

float Camera::distance_to_surface(const Eigen::Vector3f& p_W, float max_dist) const {
  if (!p_W.allFinite() || !(max_dist > 0)) return max_dist;
  RTCPointQuery q;
  q.x = p_W.x();
  q.y = p_W.y();
  q.z = p_W.z();
  q.time = 0.0f;
  q.radius = max_dist;
  RTCPointQueryContext ctx;
  rtcInitPointQueryContext(&ctx);
  PointQueryData data{scene_, max_dist};
  rtcPointQuery(impl_->rtc_scene, &q, &ctx, point_query_callback, &data);
  return data.best;
}

}  // namespace semexp::sim
