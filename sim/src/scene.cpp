#include "lasercam/sim/scene.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "lasercam/config.hpp"

namespace lasercam::sim {
namespace {

std::uint64_t hash3(std::int64_t x, std::int64_t y, std::uint64_t salt) {
  std::uint64_t h = static_cast<std::uint64_t>(x) * 0x9E3779B97F4A7C15ull ^
                    (static_cast<std::uint64_t>(y) + 0x632BE59BD9B4E019ull + salt) * 0xC2B2AE3D27D4EB4Full;
  h ^= h >> 31;
  h *= 0xBF58476D1CE4E5B9ull;
  h ^= h >> 27;
  return h;
}
double lattice(std::int64_t x, std::int64_t y) {
  return static_cast<double>(hash3(x, y, 17) >> 11) * (1.0 / 9007199254740992.0);
}
// Smooth value noise in [0, 1].
double value_noise(double x, double y) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
  double tx = x - fx, ty = y - fy;
  tx = tx * tx * (3 - 2 * tx);
  ty = ty * ty * (3 - 2 * ty);
  const double a = lattice(ix, iy), b = lattice(ix + 1, iy);
  const double c = lattice(ix, iy + 1), d = lattice(ix + 1, iy + 1);
  return (a * (1 - tx) + b * tx) * (1 - ty) + (c * (1 - tx) + d * tx) * ty;
}

Eigen::Vector3d vec3(config::Table& t, std::string_view key, const Eigen::Vector3d& fallback,
                     bool required) {
  if (!required && !t.has(key)) return fallback;
  const auto v = t.numbers(key, 3, required);
  if (v.size() != 3) return fallback;
  const Eigen::Vector3d out(v[0], v[1], v[2]);
  // inf and nan are TOML numbers; no position, angle, direction or colour may be one (a nan
  // rpy_deg made a pose NaN; fuzz_scene, docs/fuzzing.md).
  t.check(out.allFinite(), key, "must be finite");
  return out.allFinite() ? out : fallback;
}

Colour colour_of(config::Table& t, std::string_view key, const Colour& fallback) {
  Colour c = vec3(t, key, fallback, false);
  t.check(c.minCoeff() >= 0.0 && c.maxCoeff() <= 1.0, key, "colour components must be in 0..1");
  return c;
}

Eigen::Vector3d unit(config::Table& t, std::string_view key, const Eigen::Vector3d& fallback,
                     bool required) {
  Eigen::Vector3d n = vec3(t, key, fallback, required);
  t.check(n.norm() > 1e-9, key, "must not be zero");
  return n.norm() > 1e-9 ? Eigen::Vector3d(n.normalized()) : fallback;
}

Material material_of(config::Table& t) {
  const std::string m = t.string("material", "ordinary");
  t.check(m == "ordinary" || m == "retro", "material", "must be \"ordinary\" or \"retro\"");
  return m == "retro" ? Material::Retro : Material::Ordinary;
}

Texture texture_of(config::Table& t) {
  Texture tex;
  tex.colour = colour_of(t, "colour", tex.colour);
  auto tt = t.optional_table("texture");
  if (!tt) return tex;
  const std::string kind = tt->string("kind");
  if (kind == "checker") {
    tex.kind = Texture::Kind::Checker;
  } else if (kind == "stripes") {
    tex.kind = Texture::Kind::Stripes;
  } else if (kind == "noise") {
    tex.kind = Texture::Kind::Noise;
  } else {
    tt->check(false, "kind", "must be \"checker\", \"stripes\" or \"noise\"");
  }
  tex.period_m = tt->number("period", tex.period_m);
  tt->check(tex.period_m > 0.0, "period", "must be positive (metres)");
  tex.colour2 = colour_of(*tt, "colour2", tex.colour2);
  tex.amplitude = tt->number("amplitude", tex.amplitude);
  tt->check(tex.amplitude >= 0.0 && tex.amplitude <= 1.0, "amplitude", "must be in 0..1");
  return tex;
}

struct RigFile {
  Rig rig;
  RigError rig_error;
  CameraModel camera;
  LaserModel laser;
  PowerCubeModel powercube;
};

// [rig_error] (docs/simulator.md, "Rig errors"; the sign conventions are RigError's). Every
// key optional, zero by default; the limits keep the errors errors, not a different robot.
void read_rig_error(config::Table& t, RigError& e) {
  if (auto m = t.optional_table("mount")) {
    // T_arm_laser_true = T_arm_laser_nominal * mount; both halves optional.
    const Eigen::Vector3d tr = vec3(*m, "translation", Eigen::Vector3d::Zero(), false);
    const Eigen::Vector3d rpy = vec3(*m, "rpy_deg", Eigen::Vector3d::Zero(), false);
    m->check(tr.allFinite() && tr.cwiseAbs().maxCoeff() < 0.05, "translation",
             "a mount error must be under 0.05 m on each axis (metres, laser frame)");
    m->check(rpy.allFinite() && rpy.cwiseAbs().maxCoeff() < 5.0, "rpy_deg",
             "a mount error must be under 5 degrees about each axis");
    if (m->has("translation") || m->has("rpy_deg")) {
      e.mount =
          make_transform_rpy(deg_to_rad(rpy.x()), deg_to_rad(rpy.y()), deg_to_rad(rpy.z()), tr);
    }
  }
  const double zero_deg = t.number("encoder_zero_deg", 0.0);
  t.check(std::abs(zero_deg) < 5.0, "encoder_zero_deg", "must be within (-5, 5) degrees");
  e.encoder_zero_rad = deg_to_rad(zero_deg);
  const double backlash_deg = t.number("backlash_deg", 0.0);
  t.check(std::abs(backlash_deg) < 2.0, "backlash_deg",
          "must be within (-2, 2) degrees (the total play; negative: the encoder leads)");
  e.backlash_rad = deg_to_rad(backlash_deg);
  const double lag_ms = t.number("following_lag_ms", 0.0);
  t.check(lag_ms >= 0.0 && lag_ms <= 200.0, "following_lag_ms", "must be in 0..200 ms");
  e.following_lag_s = lag_ms * 1e-3;
  auto bias = [&](std::string_view key) {
    const double mm = t.number(key, 0.0);
    t.check(std::abs(mm) < 100.0, key, "must be within (-100, 100) mm");
    return mm * 1e-3;
  };
  e.range_bias_m = bias("range_bias_mm");
  e.range_bias_incidence_m = bias("range_bias_incidence_mm");
  e.range_bias_retro_m = bias("range_bias_retro_mm");
  const double latency_ms = t.number("camera_latency_ms", 0.0);
  t.check(std::abs(latency_ms) <= 200.0, "camera_latency_ms", "must be within -200..200 ms");
  e.camera_latency_s = latency_ms * 1e-3;
}

void read_laser(config::Table& t, LaserModel& l) {
  l.range_noise_m = t.number("range_noise_m", l.range_noise_m);
  t.check(l.range_noise_m >= 0.0 && l.range_noise_m < 1.0, "range_noise_m", "must be in [0, 1) m");
  l.beam_divergence_rad = t.number("beam_divergence_mrad", l.beam_divergence_rad * 1e3) * 1e-3;
  t.check(l.beam_divergence_rad >= 0.0 && l.beam_divergence_rad < 0.05, "beam_divergence_mrad",
          "must be in [0, 50) mrad");
  l.mixed_pixels = t.boolean("mixed_pixels", l.mixed_pixels);
  l.reflector_max_range_m = t.number("reflector_max_range_m", l.reflector_max_range_m);
  t.check(l.reflector_max_range_m > 0.0, "reflector_max_range_m", "must be positive");
}

void read_imaging(config::Table& t, CameraModel& c) {
  c.vignetting = t.number("vignetting", c.vignetting);
  t.check(c.vignetting >= 0.0 && c.vignetting < 1.0, "vignetting", "must be in [0, 1)");
  c.noise_sigma = t.number("noise_sigma", c.noise_sigma);
  t.check(c.noise_sigma >= 0.0 && c.noise_sigma < 64.0, "noise_sigma", "must be in [0, 64) grey levels");
  c.ambient = t.number("ambient", c.ambient);
  t.check(c.ambient >= 0.0 && c.ambient <= 1.0, "ambient", "must be in 0..1");
  c.light_dir = unit(t, "light_dir", c.light_dir, false);
}

RigFile parse_rig_file(config::Table& root) {
  RigFile r;
  auto rig = root.table("rig");
  r.rig = parse_rig(rig);
  if (auto e = root.optional_table("rig_error")) read_rig_error(*e, r.rig_error);
  auto cam = root.table("camera");
  CameraModel& c = r.camera;
  c.width = static_cast<int>(cam.integer("width", c.width));
  c.height = static_cast<int>(cam.integer("height", c.height));
  cam.check(c.width > 0 && c.width <= 8192, "width", "must be in 1..8192");
  cam.check(c.height > 0 && c.height <= 8192, "height", "must be in 1..8192");
  c.fps = cam.number("fps", c.fps);
  cam.check(c.fps > 0.0 && c.fps <= 120.0, "fps", "must be in (0, 120]");
  c.fx = cam.number("fx");
  c.fy = cam.number("fy");
  c.cx = cam.number("cx");
  c.cy = cam.number("cy");
  cam.check(c.fx > 0 && c.fy > 0, "fx", "focal lengths must be positive");
  const auto d = cam.numbers("distortion", 5, false);
  for (std::size_t i = 0; i < d.size() && i < 5; ++i) c.distortion[i] = d[i];
  // The camera's pose on the arm, T_arm_camera (easier to write); stored as T_camera_arm.
  c.T_camera_arm = cam.transform("T_arm_camera").inverse();
  c.exposure_us = static_cast<int>(cam.integer("exposure_us", c.exposure_us));
  cam.check(c.exposure_us > 0 && c.exposure_us < 1000000, "exposure_us", "must be in 1..999999");
  c.jpeg_quality = static_cast<int>(cam.integer("jpeg_quality", c.jpeg_quality));
  cam.check(c.jpeg_quality >= 10 && c.jpeg_quality <= 100, "jpeg_quality", "must be in 10..100");
  read_imaging(cam, c);
  if (auto l = root.optional_table("laser")) read_laser(*l, r.laser);
  PowerCubeModel& p = r.powercube;
  p.min_position = r.rig.tilt_min_rad - 0.2;
  p.max_position = r.rig.tilt_max_rad + 0.2;
  if (auto pc = root.optional_table("powercube")) {
    p.module_id = static_cast<int>(pc->integer("module_id", p.module_id));
    pc->check(p.module_id >= 1 && p.module_id <= 31, "module_id", "must be in 1..31");
    p.home_velocity = pc->number("home_velocity", p.home_velocity);
    pc->check(p.home_velocity > 0, "home_velocity", "must be positive");
    p.power_up_position = pc->number("power_up_position", p.power_up_position);
    p.max_velocity = pc->number("max_velocity", p.max_velocity);
    p.max_acceleration = pc->number("max_acceleration", p.max_acceleration);
    p.ramp_velocity = pc->number("ramp_velocity", p.ramp_velocity);
    p.ramp_acceleration = pc->number("ramp_acceleration", p.ramp_acceleration);
    pc->check(p.max_velocity > 0 && p.max_acceleration > 0, "max_velocity", "limits must be positive");
    pc->check(p.ramp_velocity > 0 && p.ramp_acceleration > 0, "ramp_velocity",
              "ramp values must be positive");
    p.min_position = pc->number("min_position", p.min_position);
    p.max_position = pc->number("max_position", p.max_position);
    pc->check(p.min_position < p.max_position, "max_position", "must exceed min_position");
  }
  return r;
}

std::string slurp(const std::string& path, bool* ok) {
  std::ifstream in(path, std::ios::binary);
  *ok = static_cast<bool>(in);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

Colour Texture::at(double u, double v) const {
  switch (kind) {
    case Kind::Solid:
      return colour;
    case Kind::Checker: {
      const auto i = static_cast<std::int64_t>(std::floor(u / period_m));
      const auto j = static_cast<std::int64_t>(std::floor(v / period_m));
      return ((i + j) & 1) ? colour2 : colour;
    }
    case Kind::Stripes: {
      const auto i = static_cast<std::int64_t>(std::floor(u / period_m));
      return (i & 1) ? colour2 : colour;
    }
    case Kind::Noise: {
      const double n = 0.5 * value_noise(u / period_m, v / period_m) +
                       0.5 * value_noise(2.7 * u / period_m + 11.0, 2.7 * v / period_m + 5.0);
      return (colour * (1.0 + amplitude * (2.0 * n - 1.0))).cwiseMax(0.0).cwiseMin(1.0);
    }
    case Kind::Chessboard: {
      const double uu = u - margin_m, vv = v - margin_m;
      const double w = (cols + 1) * period_m, h = (rows + 1) * period_m;
      if (uu < 0 || vv < 0 || uu >= w || vv >= h) return colour2;  // white margin
      const auto i = static_cast<std::int64_t>(std::floor(uu / period_m));
      const auto j = static_cast<std::int64_t>(std::floor(vv / period_m));
      return ((i + j) & 1) ? colour2 : colour;
    }
  }
  return colour;
}

void add_rect(Scene& s, int object, const Eigen::Vector3d& centre, const Eigen::Vector3d& normal,
              const Eigen::Vector3d& u_hint, double size_u, double size_v) {
  Primitive p;
  p.shape = Primitive::Shape::Rect;
  p.centre = centre;
  p.normal = normal.normalized();
  Eigen::Vector3d u = u_hint - p.normal * p.normal.dot(u_hint);
  if (u.norm() < 1e-6) {
    u = p.normal.unitOrthogonal();
  }
  p.u = u.normalized();
  p.v = p.normal.cross(p.u);
  p.half_u = 0.5 * size_u;
  p.half_v = 0.5 * size_v;
  p.object = object;
  s.primitives.push_back(p);
}

void add_disc(Scene& s, int object, const Eigen::Vector3d& centre, const Eigen::Vector3d& normal,
              double radius) {
  Primitive p;
  p.shape = Primitive::Shape::Disc;
  p.centre = centre;
  p.normal = normal.normalized();
  p.u = p.normal.unitOrthogonal();
  p.v = p.normal.cross(p.u);
  p.half_u = p.half_v = radius;
  p.object = object;
  s.primitives.push_back(p);
}

void add_box(Scene& s, int object, const Eigen::Vector3d& c, const Eigen::Vector3d& size,
             double yaw) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d X = R.col(0), Y = R.col(1), Z = R.col(2);
  for (int sgn : {-1, 1}) {
    add_rect(s, object, c + sgn * 0.5 * size.x() * X, sgn * X, Y, size.y(), size.z());
    add_rect(s, object, c + sgn * 0.5 * size.y() * Y, sgn * Y, X, size.x(), size.z());
    add_rect(s, object, c + sgn * 0.5 * size.z() * Z, sgn * Z, X, size.x(), size.y());
  }
}

Result<Scene> parse_scene(const std::string& text, const std::string& name,
                          const std::string& dir, const std::string& rig_override) {
  auto doc = config::Document::parse_string(text, name);
  if (!doc) return fail(doc.error().to_string());
  config::Table root = doc->root();
  Scene s;
  s.file = name;
  const std::string rig_name = root.string("rig");
  if (auto e = doc->error()) return fail(e->to_string());
  s.rig_file =
      rig_override.empty() ? (std::filesystem::path(dir) / rig_name).string() : rig_override;
  auto rig = config::load<RigFile>(s.rig_file, parse_rig_file);
  if (!rig) {
    const char* how = rig_override.empty() ? " (rig file named by " : " (rig file given for ";
    return fail(rig.error().to_string(), how, name, ")");
  }
  s.rig = rig->rig;
  s.rig_error = rig->rig_error;
  s.camera = rig->camera;
  s.laser = rig->laser;
  s.powercube = rig->powercube;

  s.seed = static_cast<std::uint64_t>(root.integer("seed", 1));
  s.background = colour_of(root, "background", s.background);
  if (auto l = root.optional_table("laser")) read_laser(*l, s.laser);
  if (auto im = root.optional_table("imaging")) read_imaging(*im, s.camera);
  if (auto od = root.optional_table("odometry")) {
    OdometryModel m;
    m.rate_hz = od->number("rate_hz", m.rate_hz);
    od->check(m.rate_hz > 0.0 && m.rate_hz <= 1000.0, "rate_hz", "must be in (0, 1000] Hz");
    m.drift_translation = od->number("drift_translation", m.drift_translation);
    od->check(m.drift_translation >= 0.0 && m.drift_translation < 0.5, "drift_translation",
              "must be a fraction of the distance in [0, 0.5) (0.02 = 2 %)");
    m.drift_yaw_rad_per_m =
        deg_to_rad(od->number("drift_yaw_deg_per_m", rad_to_deg(m.drift_yaw_rad_per_m)));
    od->check(m.drift_yaw_rad_per_m >= 0.0 && m.drift_yaw_rad_per_m < deg_to_rad(20.0),
              "drift_yaw_deg_per_m", "must be in [0, 20) degrees per metre");
    m.noise_m = od->number("noise_m", m.noise_m);
    od->check(m.noise_m >= 0.0 && m.noise_m < 1.0, "noise_m", "must be in [0, 1) m");
    m.noise_rad = deg_to_rad(od->number("noise_deg", rad_to_deg(m.noise_rad)));
    od->check(m.noise_rad >= 0.0 && m.noise_rad < deg_to_rad(10.0), "noise_deg",
              "must be in [0, 10) degrees");
    const std::int64_t seed = od->integer("seed", static_cast<std::int64_t>(s.seed));
    od->check(seed >= 0, "seed", "must not be negative");
    m.seed = static_cast<std::uint64_t>(seed);
    m.frame = od->string("frame", m.frame);
    od->check(!m.frame.empty(), "frame", "must not be empty");
    s.odometry = m;
  }

  for (auto& t : root.tables("pose")) {
    RobotPose p;
    const Eigen::Vector3d tr = vec3(t, "translation", Eigen::Vector3d::Zero(), true);
    const Eigen::Vector3d rpy = vec3(t, "rpy_deg", Eigen::Vector3d::Zero(), false);
    p.T_world_base = make_transform_rpy(deg_to_rad(rpy.x()), deg_to_rad(rpy.y()),
                                        deg_to_rad(rpy.z()), tr);
    p.light.gain = t.number("gain", 1.0);
    t.check(p.light.gain > 0.0 && p.light.gain < 10.0, "gain", "must be in (0, 10)");
    p.light.white_balance = vec3(t, "white_balance", Colour(1, 1, 1), false);
    t.check(p.light.white_balance.minCoeff() > 0.0 && p.light.white_balance.maxCoeff() < 4.0,
            "white_balance", "components must be in (0, 4)");
    s.poses.push_back(p);
  }
  root.check(!s.poses.empty(), "pose", "a scene needs at least one [[pose]]");

  auto next_object = [&](Object::Kind kind, config::Table& t, const char* prefix) {
    Object o;
    o.kind = kind;
    o.name = t.string("name", prefix + std::to_string(s.objects.size()));
    s.objects.push_back(o);
    return static_cast<int>(s.objects.size()) - 1;
  };

  for (auto& t : root.tables("plane")) {
    const int id = next_object(Object::Kind::Plane, t, "plane");
    Object& o = s.objects.back();
    o.material = material_of(t);
    o.texture = texture_of(t);
    const Eigen::Vector3d c = vec3(t, "center", Eigen::Vector3d::Zero(), true);
    const Eigen::Vector3d n = unit(t, "normal", Eigen::Vector3d::UnitZ(), true);
    const Eigen::Vector3d u = unit(t, "u_axis", n.unitOrthogonal(), false);
    t.check(std::abs(u.dot(n)) < 0.999, "u_axis", "must not be parallel to the normal");
    const auto size = t.numbers("size", 2, true);
    const double su = size.size() == 2 ? size[0] : 1.0, sv = size.size() == 2 ? size[1] : 1.0;
    t.check(su > 0 && sv > 0, "size", "both sides must be positive");
    o.centre = c;
    o.normal = n;
    add_rect(s, id, c, n, u, su, sv);
  }
  for (auto& t : root.tables("box")) {
    const int id = next_object(Object::Kind::Box, t, "box");
    Object& o = s.objects.back();
    o.material = material_of(t);
    o.texture = texture_of(t);
    const Eigen::Vector3d c = vec3(t, "center", Eigen::Vector3d::Zero(), true);
    const Eigen::Vector3d sz = vec3(t, "size", Eigen::Vector3d::Ones(), true);
    t.check(sz.minCoeff() > 0.0, "size", "all sides must be positive");
    const double yaw = deg_to_rad(t.number("yaw_deg", 0.0));
    o.centre = c;
    add_box(s, id, c, sz.cwiseMax(1e-6), yaw);
  }
  for (auto& t : root.tables("reflector")) {
    const int id = next_object(Object::Kind::Reflector, t, "reflector");
    Object& o = s.objects.back();
    o.material = Material::Retro;
    o.texture.colour = colour_of(t, "colour", Colour(1.0, 0.45, 0.0));
    const std::string shape = t.string("shape", "disc");
    t.check(shape == "disc" || shape == "square", "shape", "must be \"disc\" or \"square\"");
    o.centre = vec3(t, "center", Eigen::Vector3d::Zero(), true);
    o.normal = unit(t, "normal", Eigen::Vector3d::UnitX(), true);
    o.size_m = t.number("size");
    t.check(o.size_m > 0.0 && o.size_m < 5.0, "size", "must be in (0, 5) m (diameter or side)");
    // Mounted a hair in front of whatever it is stuck on.
    if (shape == "square") {
      add_rect(s, id, o.centre, o.normal, Eigen::Vector3d::UnitZ().cross(o.normal), o.size_m,
               o.size_m);
    } else {
      add_disc(s, id, o.centre, o.normal, 0.5 * o.size_m);
    }
  }
  for (auto& t : root.tables("chessboard")) {
    const int id = next_object(Object::Kind::Chessboard, t, "chessboard");
    Object& o = s.objects.back();
    Texture& tex = o.texture;
    tex.kind = Texture::Kind::Chessboard;
    tex.colour = colour_of(t, "black", Colour(0.03, 0.03, 0.03));
    tex.colour2 = colour_of(t, "white", Colour(0.92, 0.92, 0.92));
    tex.cols = static_cast<int>(t.integer("cols"));
    tex.rows = static_cast<int>(t.integer("rows"));
    t.check(tex.cols >= 2 && tex.rows >= 2 && tex.cols <= 40 && tex.rows <= 40, "cols",
            "inner corners: cols and rows must be in 2..40");
    tex.period_m = t.number("square");
    t.check(tex.period_m > 0.0 && tex.period_m < 1.0, "square", "must be in (0, 1) m");
    tex.margin_m = t.number("margin", tex.period_m);
    t.check(tex.margin_m >= 0.0, "margin", "must not be negative");
    o.centre = vec3(t, "center", Eigen::Vector3d::Zero(), true);
    o.normal = unit(t, "normal", Eigen::Vector3d::UnitX(), true);
    const Eigen::Vector3d u = unit(t, "u_axis", Eigen::Vector3d::UnitY(), false);
    const double w = (tex.cols + 1) * tex.period_m + 2 * tex.margin_m;
    const double h = (tex.rows + 1) * tex.period_m + 2 * tex.margin_m;
    add_rect(s, id, o.centre, o.normal, u, w, h);
  }
  root.check(!s.primitives.empty(), "plane", "a scene needs at least one surface");
  doc->reject_unknown_keys();
  if (auto e = doc->error()) return fail(e->to_string());
  return s;
}

Result<Scene> load_scene(const std::string& path, const std::string& rig_override) {
  bool ok = false;
  const std::string text = slurp(path, &ok);
  if (!ok) return fail(path, ": cannot read the scene file");
  return parse_scene(text, path, std::filesystem::path(path).parent_path().string(), rig_override);
}

}  // namespace lasercam::sim
