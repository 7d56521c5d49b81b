#include "lasercam/sim/raycast.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace lasercam::sim {

RayCaster::RayCaster(const Scene& scene) : scene_(scene) {
  const auto n = scene_.primitives.size();
  lo_.resize(n);
  hi_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Primitive& p = scene_.primitives[i];
    const Eigen::Vector3d ext =
        (p.u * p.half_u).cwiseAbs() + (p.v * p.half_v).cwiseAbs() + Eigen::Vector3d::Constant(1e-6);
    lo_[i] = p.centre - ext;
    hi_[i] = p.centre + ext;
  }
  order_.resize(n);
  std::iota(order_.begin(), order_.end(), 0);
  if (n > 0) build(0, static_cast<int>(n));
}

int RayCaster::build(int first, int count) {
  Node node;
  node.lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::max());
  node.hi = -node.lo;
  for (int i = first; i < first + count; ++i) {
    node.lo = node.lo.cwiseMin(lo_[static_cast<std::size_t>(order_[static_cast<std::size_t>(i)])]);
    node.hi = node.hi.cwiseMax(hi_[static_cast<std::size_t>(order_[static_cast<std::size_t>(i)])]);
  }
  const int index = static_cast<int>(nodes_.size());
  nodes_.push_back(node);
  if (count <= 4) {
    nodes_[static_cast<std::size_t>(index)].first = first;
    nodes_[static_cast<std::size_t>(index)].count = count;
    return index;
  }
  int axis = 0;
  (node.hi - node.lo).maxCoeff(&axis);
  auto centre = [&](int prim) {
    return lo_[static_cast<std::size_t>(prim)][axis] + hi_[static_cast<std::size_t>(prim)][axis];
  };
  const auto b = order_.begin() + first;
  std::nth_element(b, b + count / 2, b + count, [&](int a, int c) { return centre(a) < centre(c); });
  const int left = build(first, count / 2);
  const int right = build(first + count / 2, count - count / 2);
  nodes_[static_cast<std::size_t>(index)].left = left;
  nodes_[static_cast<std::size_t>(index)].right = right;
  return index;
}

std::optional<double> RayCaster::intersect(int prim, const Eigen::Vector3d& o,
                                           const Eigen::Vector3d& d, double tmax,
                                           double tmin) const {
  const Primitive& p = scene_.primitives[static_cast<std::size_t>(prim)];
  const double denom = p.normal.dot(d);
  if (std::abs(denom) < 1e-12) return std::nullopt;
  const double t = p.normal.dot(p.centre - o) / denom;
  if (t <= tmin || t > tmax) return std::nullopt;
  const Eigen::Vector3d q = o + t * d - p.centre;
  const double a = q.dot(p.u), b = q.dot(p.v);
  if (p.shape == Primitive::Shape::Rect) {
    if (std::abs(a) > p.half_u || std::abs(b) > p.half_v) return std::nullopt;
  } else if (a * a + b * b > p.half_u * p.half_u) {
    return std::nullopt;
  }
  return t;
}

std::optional<Hit> RayCaster::cast(const Eigen::Vector3d& origin, Eigen::Vector3d d,
                                   double max_distance, double min_distance) const {
  if (nodes_.empty() || d.norm() < 1e-15) return std::nullopt;
  d.normalize();
  const Eigen::Vector3d inv(1.0 / d.x(), 1.0 / d.y(), 1.0 / d.z());
  double best = max_distance;
  int best_prim = -1;
  int stack[64];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& n = nodes_[static_cast<std::size_t>(stack[--top])];
    // Slab test.
    double t0 = min_distance, t1 = best;
    bool miss = false;
    for (int k = 0; k < 3; ++k) {
      double ta = (n.lo[k] - origin[k]) * inv[k];
      double tb = (n.hi[k] - origin[k]) * inv[k];
      if (std::isnan(ta) || std::isnan(tb)) continue;  // ray in the slab plane
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
      if (t0 > t1) {
        miss = true;
        break;
      }
    }
    if (miss) continue;
    if (n.left < 0) {
      for (int i = n.first; i < n.first + n.count; ++i) {
        const int prim = order_[static_cast<std::size_t>(i)];
        if (auto t = intersect(prim, origin, d, best, min_distance)) {
          best = *t;
          best_prim = prim;
        }
      }
    } else if (top < 62) {
      stack[top++] = n.left;
      stack[top++] = n.right;
    }
  }
  if (best_prim < 0) return std::nullopt;
  const Primitive& p = scene_.primitives[static_cast<std::size_t>(best_prim)];
  Hit h;
  h.distance = best;
  h.point = origin + best * d;
  h.normal = p.normal.dot(d) < 0 ? p.normal : Eigen::Vector3d(-p.normal);
  h.object = p.object;
  h.primitive = best_prim;
  h.material = scene_.objects[static_cast<std::size_t>(p.object)].material;
  h.colour = surface_colour(best_prim, h.point);
  return h;
}

Colour RayCaster::surface_colour(int prim, const Eigen::Vector3d& q) const {
  const Primitive& p = scene_.primitives[static_cast<std::size_t>(prim)];
  const Object& o = scene_.objects[static_cast<std::size_t>(p.object)];
  const Eigen::Vector3d r = q - p.centre;
  const double u = r.dot(p.u) + p.half_u + p.tex_offset.x();
  const double v = r.dot(p.v) + p.half_v + p.tex_offset.y();
  return o.texture.at(u, v);
}

double RayCaster::nearest(int prim, const Eigen::Vector3d& x, Eigen::Vector3d* q) const {
  const Primitive& p = scene_.primitives[static_cast<std::size_t>(prim)];
  const Eigen::Vector3d r = x - p.centre;
  double a = r.dot(p.u), b = r.dot(p.v);
  if (p.shape == Primitive::Shape::Rect) {
    a = std::clamp(a, -p.half_u, p.half_u);
    b = std::clamp(b, -p.half_v, p.half_v);
  } else {
    const double rr = std::hypot(a, b);
    if (rr > p.half_u) {
      a *= p.half_u / rr;
      b *= p.half_u / rr;
    }
  }
  *q = p.centre + a * p.u + b * p.v;
  return (x - *q).norm();
}

int RayCaster::nearest_primitive(const Eigen::Vector3d& x, double* dist,
                                 Eigen::Vector3d* q) const {
  int best = -1;
  double bd = std::numeric_limits<double>::max();
  int best_kind_rank = 3;
  for (int i = 0; i < static_cast<int>(scene_.primitives.size()); ++i) {
    Eigen::Vector3d qi;
    const double di = nearest(i, x, &qi);
    // Reflectors and chessboards sit a hair in front of walls: prefer them on ties.
    const auto kind = scene_.objects[static_cast<std::size_t>(
                                         scene_.primitives[static_cast<std::size_t>(i)].object)]
                          .kind;
    const int rank = (kind == Object::Kind::Reflector || kind == Object::Kind::Chessboard) ? 0 : 1;
    if (di < bd - 1e-9 || (std::abs(di - bd) <= 1e-9 && rank < best_kind_rank)) {
      bd = di;
      best = i;
      best_kind_rank = rank;
      *q = qi;
    }
  }
  *dist = bd;
  return best;
}

double RayCaster::distance_to_surface(const Eigen::Vector3d& p) const {
  double d = std::numeric_limits<double>::max();
  Eigen::Vector3d q;
  (void)nearest_primitive(p, &d, &q);
  return d;
}

std::optional<int> RayCaster::object_at(const Eigen::Vector3d& p, double tolerance) const {
  double d = 0;
  Eigen::Vector3d q;
  const int prim = nearest_primitive(p, &d, &q);
  if (prim < 0 || d > tolerance) return std::nullopt;
  return scene_.primitives[static_cast<std::size_t>(prim)].object;
}

std::optional<Colour> RayCaster::colour_at(const Eigen::Vector3d& p, double tolerance) const {
  double d = 0;
  Eigen::Vector3d q;
  const int prim = nearest_primitive(p, &d, &q);
  if (prim < 0 || d > tolerance) return std::nullopt;
  return surface_colour(prim, q);
}

}  // namespace lasercam::sim
