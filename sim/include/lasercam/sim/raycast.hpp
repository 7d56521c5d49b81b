// Closest-hit ray casting against a scene's primitives (a small BVH), and the ground-truth
// helpers tests need (distance to the nearest true surface, true colour, which object).
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "lasercam/sim/scene.hpp"

namespace lasercam::sim {

struct Hit {
  double distance = 0.0;         // along the (unit) ray
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // facing the ray origin
  Material material = Material::Ordinary;
  Colour colour = Colour::Zero();  // true surface colour (linear RGB 0..1), before lighting
  int object = -1;
  int primitive = -1;
};

class RayCaster {
 public:
  explicit RayCaster(const Scene& scene);

  // Closest hit with distance in (min_distance, max_distance]; direction need not be unit.
  [[nodiscard]] std::optional<Hit> cast(const Eigen::Vector3d& origin, Eigen::Vector3d direction,
                                        double max_distance = 1e9,
                                        double min_distance = 1e-6) const;

  // Distance from p to the nearest point of any true surface.
  [[nodiscard]] double distance_to_surface(const Eigen::Vector3d& p) const;
  // The object whose surface is nearest to p, if within tolerance.
  [[nodiscard]] std::optional<int> object_at(const Eigen::Vector3d& p, double tolerance) const;
  // The true colour of the surface nearest to p (within tolerance).
  [[nodiscard]] std::optional<Colour> colour_at(const Eigen::Vector3d& p, double tolerance) const;

  [[nodiscard]] const Scene& scene() const { return scene_; }

 private:
  struct Node {
    Eigen::Vector3d lo, hi;
    int left = -1, right = -1;  // children (inner node)
    int first = 0, count = 0;   // primitives [first, first+count) of order_ (leaf)
  };
  int build(int first, int count);
  [[nodiscard]] std::optional<double> intersect(int prim, const Eigen::Vector3d& o,
                                                const Eigen::Vector3d& d, double tmax,
                                                double tmin) const;
  // Nearest point of primitive `prim` to p, and the distance.
  [[nodiscard]] double nearest(int prim, const Eigen::Vector3d& p, Eigen::Vector3d* q) const;
  [[nodiscard]] int nearest_primitive(const Eigen::Vector3d& p, double* dist,
                                      Eigen::Vector3d* q) const;
  [[nodiscard]] Colour surface_colour(int prim, const Eigen::Vector3d& q) const;

  const Scene& scene_;
  std::vector<int> order_;
  std::vector<Node> nodes_;
  std::vector<Eigen::Vector3d> lo_, hi_;  // per-primitive bounds
};

}  // namespace lasercam::sim
