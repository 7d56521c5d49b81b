#include "lasercam/sim/world.hpp"

#include <algorithm>
#include <cmath>

#include "lasercam/sim/beam_geometry.hpp"

namespace lasercam::sim {

World::World(const Scene& scene)
    : scene_(scene), caster_(scene), tilt_(scene.powercube.power_up_position) {}

void World::on_home(double t) {
  on_interrupt(t);
  next_is_positioning_ = true;
}

void World::on_interrupt(double t) {
  // The command stops at t; the arm, following it, lag later.
  const double arm_t = t + scene_.rig_error.following_lag_s;
  if (!sweeps_.empty() && sweeps_.back().end > arm_t) {
    sweeps_.back().end = arm_t;
    sweeps_.back().end_tilt = tilt_.position(t);
  }
  have_ramp_ = false;
}

void World::on_ramp(double t, double t_end, double target) {
  on_interrupt(t);
  if (next_is_positioning_) {
    next_is_positioning_ = false;
    have_ramp_ = true;
    return;
  }
  SweepRecord s;
  s.index = static_cast<int>(sweeps_.size());
  s.start = t + scene_.rig_error.following_lag_s;
  s.end = t_end + scene_.rig_error.following_lag_s;
  s.start_tilt = tilt_.position(t);
  s.end_tilt = target;
  s.pose = std::min(s.index, static_cast<int>(scene_.poses.size()) - 1);
  sweeps_.push_back(s);
  have_ramp_ = true;
}

int World::sweep_at(double t) const {
  for (auto it = sweeps_.rbegin(); it != sweeps_.rend(); ++it) {
    if (t >= it->start && t < it->end) return it->index;
    if (it->end <= t) break;
  }
  return -1;
}

int World::pose_index(double t) const {
  int ended = 0;
  for (auto it = sweeps_.rbegin(); it != sweeps_.rend(); ++it) {
    if (it->end <= t) {
      ended = it->index + 1;
      break;
    }
  }
  return std::min(ended, static_cast<int>(scene_.poses.size()) - 1);
}

double World::encoder_tilt(double t) const {
  return tilt_.position(t - scene_.rig_error.following_lag_s);
}

double World::encoder_velocity(double t) const {
  return tilt_.velocity(t - scene_.rig_error.following_lag_s);
}

int World::backlash_side(double t) const {
  return tilt_.direction(t - scene_.rig_error.following_lag_s);
}

double World::true_tilt(double t) const {
  const RigError& e = scene_.rig_error;
  return encoder_tilt(t) - e.encoder_zero_rad - backlash_side(t) * (0.5 * e.backlash_rad);
}

bool World::arm_moving(double t) const {
  return tilt_.moving(t - scene_.rig_error.following_lag_s);
}

Isometry World::T_world_base(double t) const { return scene_.pose(pose_index(t)).T_world_base; }

Isometry World::T_world_arm(double t) const {
  return T_world_base(t) * arm_in_base(scene_.rig.tilt_axis, true_tilt(t));
}

Isometry World::T_world_laser(double t) const { return T_world_arm(t) * scene_.T_arm_laser_true(); }

Isometry World::T_world_camera(double t) const {
  return T_world_arm(t) * scene_.camera.T_camera_arm.inverse();
}

BeamSample World::cast_beam(double t, double angle, double max_range_m,
                            std::mt19937_64& rng) const {
  return cast_beam_from(T_world_laser(t), angle, max_range_m, rng);
}

BeamSample World::cast_beam_from(const Isometry& T, double angle, double max_range_m,
                                 std::mt19937_64& rng) const {
  const LaserModel& L = scene_.laser;
  const Eigen::Vector3d origin = T.translation();
  const Eigen::Matrix3d& R = T.linear();
  auto dir = [&](double a, double e) { return Eigen::Vector3d(R * beam_direction(a, e)); };
  constexpr double kCast = 80.0;
  BeamSample out;
  const auto centre = caster_.cast(origin, dir(angle, 0.0), kCast);
  // The footprint: the centre ray and six around it at up to half the divergence.
  struct Sub {
    std::optional<Hit> hit;
  };
  std::vector<Sub> subs;
  subs.push_back({centre});
  if (L.mixed_pixels && L.beam_divergence_rad > 0.0) {
    const double h = 0.5 * L.beam_divergence_rad;
    const double offs[6][2] = {{-h, 0}, {h, 0}, {-0.5 * h, 0}, {0.5 * h, 0}, {0, -0.7 * h}, {0, 0.7 * h}};
    for (const auto& o : offs) subs.push_back({caster_.cast(origin, dir(angle + o[0], o[1]), kCast)});
  }
  double near = 1e18;
  int near_object = -1;
  for (const auto& s : subs) {
    if (s.hit && s.hit->distance < near) {
      near = s.hit->distance;
      near_object = s.hit->object;
    }
  }
  if (near > 1e17) return out;  // nothing at all: no return
  const double gap = std::max(0.05, 4.0 * L.range_noise_m);
  int n_near = 0, n_far = 0, n_miss = 0, n_retro = 0;
  double sum_near = 0, sum_far = 0;
  for (const auto& s : subs) {
    if (!s.hit) {
      ++n_miss;
      continue;
    }
    if (s.hit->material == Material::Retro) ++n_retro;
    // One surface (the nearest object, or anything within the gap of it) or a second one
    // behind a depth edge. A surface seen at grazing incidence spans a range of depths
    // across the footprint but is still one surface.
    if (s.hit->distance < near + gap || s.hit->object == near_object) {
      ++n_near;
      sum_near += s.hit->distance;
    } else {
      ++n_far;
      sum_far += s.hit->distance;
    }
  }
  const double n = static_cast<double>(subs.size());
  const double w_near = n_near / n;
  double range = 0.0;
  if (n_far == 0 && n_miss == 0) {
    range = centre ? centre->distance : sum_near / n_near;
  } else if (w_near >= 0.85 || (n_far == 0 && w_near >= 0.5)) {
    range = centre && centre->distance < near + gap ? centre->distance : sum_near / n_near;
  } else if (n_far > 0 && w_near <= 0.15) {
    range = sum_far / n_far;
  } else if (n_far > 0) {
    const double far = sum_far / n_far;
    const double w = static_cast<double>(n_near) / (n_near + n_far);
    range = w * (sum_near / n_near) + (1.0 - w) * far;
    out.mixed = true;
  } else {
    return out;  // mostly sky: no return
  }
  out.true_range_m = centre ? centre->distance : 0.0;
  // The footprint measured another surface than the centre ray's: a footprint effect.
  if (!centre || std::abs(range - centre->distance) > 1e-9) out.mixed = true;
  // Grazing incidence: too little light comes back.
  const Hit* main = centre ? &*centre : nullptr;
  const RigError& err = scene_.rig_error;
  double bias = err.range_bias_m;
  if (main) {
    const double cos_inc = std::abs(main->normal.dot(dir(angle, 0.0)));
    if (cos_inc < 0.035) {
      out.kind = BeamSample::Kind::Weak;
      return out;
    }
    // The scanner's range bias: by material, and longer at grazing incidence.
    bias = (main->material == Material::Retro ? err.range_bias_retro_m : err.range_bias_m) +
           err.range_bias_incidence_m * (1.0 - cos_inc);
    if (main->material == Material::Retro && n_retro > 0 && range < L.reflector_max_range_m) {
      const double frac = static_cast<double>(n_retro) / n;
      const double by_range = 1.0 - range / L.reflector_max_range_m;
      out.reflect = std::clamp(frac * (0.35 + 0.65 * cos_inc) * (0.3 + 0.7 * by_range), 1e-3, 1.0);
    }
  }
  range += bias;
  std::normal_distribution<double> noise(0.0, L.range_noise_m);
  range += L.range_noise_m > 0 ? noise(rng) : 0.0;
  out.range_m = std::max(0.0, range);
  out.kind = range > max_range_m ? BeamSample::Kind::TooFar : BeamSample::Kind::Valid;
  return out;
}

}  // namespace lasercam::sim
