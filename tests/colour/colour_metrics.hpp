// Colour error and delta-E spread against true surface colours (corridor-loop tests).
#pragma once

#include <algorithm>
#include <cstdio>
#include <map>
#include <vector>

#include <Eigen/Core>
#include <gtest/gtest.h>

#include "lasercam/ws/cloud.hpp"
#include "lasercam/ws/colour.hpp"
#include "lasercam/ws/fusion.hpp"

namespace lasercam::ws::test {

struct Truth {
  Eigen::Vector3f rgb;  // 0..255
  int primitive = -1;
  bool uniform = false;  // a solid-textured ordinary surface
};

struct Metrics {
  double error_rgb = 0.0;   // mean |observed - truth| (RGB distance, 0..255 units)
  double error_de = 0.0;    // mean delta-E76 against the truth
  double spread_de = 0.0;   // mean delta-E76 from each uniform surface's mean colour
  std::size_t n = 0;
  std::size_t surfaces = 0;
};

inline Metrics measure(const Cloud& c, const std::vector<Truth>& truth) {
  Metrics m;
  std::map<int, std::pair<Eigen::Vector3d, std::size_t>> mean_lab;
  std::vector<Eigen::Vector3f> lab(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (!c.coloured(i)) continue;
    const Eigen::Vector3f o(c.rgb[i].r, c.rgb[i].g, c.rgb[i].b);
    lab[i] = srgb_to_lab(o);
    m.error_rgb += (o - truth[i].rgb).norm();
    m.error_de += delta_e76(lab[i], srgb_to_lab(truth[i].rgb));
    ++m.n;
    if (truth[i].uniform) {
      auto& e = mean_lab[truth[i].primitive];
      if (e.second == 0) e.first.setZero();
      e.first += lab[i].cast<double>();
      ++e.second;
    }
  }
  m.error_rgb /= static_cast<double>(m.n);
  m.error_de /= static_cast<double>(m.n);
  std::size_t ns = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (!c.coloured(i) || !truth[i].uniform) continue;
    const auto& e = mean_lab[truth[i].primitive];
    if (e.second < 200) continue;
    m.spread_de += delta_e76(lab[i], (e.first / static_cast<double>(e.second)).cast<float>());
    ++ns;
  }
  for (const auto& [p, e] : mean_lab) m.surfaces += e.second >= 200 ? 1 : 0;
  m.spread_de /= static_cast<double>(std::max<std::size_t>(ns, 1));
  return m;
}


// One row of a docs/colour.md table, as published (two decimals).
struct DocRow {
  const char* stage;
  double error_rgb, error_de, spread_de;
};

// Each figure of a row against the published one: |measured - published| <= margin (in the
// figure's own units), so that a doc that no longer matches the code fails here.
inline void expect_row(const Metrics& m, const DocRow& doc, double margin) {
  EXPECT_NEAR(m.error_rgb, doc.error_rgb, margin) << doc.stage << ": colour error (RGB)";
  EXPECT_NEAR(m.error_de, doc.error_de, margin) << doc.stage << ": colour error (dE76)";
  EXPECT_NEAR(m.spread_de, doc.spread_de, margin) << doc.stage << ": dE76 spread";
}

inline void print_table(const Metrics& raw, const Metrics& fused, const Metrics& gain,
                        const Metrics& gain_fused) {
  std::printf("| stage | colour error (RGB) | colour error (dE76) | dE76 spread on uniform surfaces |\n");
  std::printf("| --- | --- | --- | --- |\n");
  auto row = [](const char* name, const Metrics& m) {
    std::printf("| %s | %.2f | %.2f | %.2f |\n", name, m.error_rgb, m.error_de, m.spread_de);
  };
  row("before fusion", raw);
  row("fusion (r = 5 cm)", fused);
  row("gain compensation only", gain);
  row("gain compensation + fusion", gain_fused);
}

}  // namespace lasercam::ws::test
