#include "tk/synth/rasterizer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "tk/core/parallel.hpp"

namespace tk::synth {
namespace {
constexpr int kBandRows = 16;
}

VisibilityBuffer Rasterize(const std::vector<ProjectedVertex>& vertices,
                           const std::vector<Eigen::Vector3i>& triangles, int width, int height) {
  VisibilityBuffer out;
  out.width = width;
  out.height = height;
  const std::size_t n = static_cast<std::size_t>(width) * height;
  out.triangle.assign(n, -1);
  out.w1.assign(n, 0.f);
  out.w2.assign(n, 0.f);
  out.depth.assign(n, std::numeric_limits<float>::infinity());
  const int bands = (height + kBandRows - 1) / kBandRows;
  std::vector<std::vector<std::int32_t>> binned(bands);
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    const ProjectedVertex& a = vertices[triangles[t][0]];
    const ProjectedVertex& b = vertices[triangles[t][1]];
    const ProjectedVertex& c = vertices[triangles[t][2]];
    if (!a.valid || !b.valid || !c.valid) continue;
    const double min_y = std::min({a.y, b.y, c.y}), max_y = std::max({a.y, b.y, c.y});
    const double min_x = std::min({a.x, b.x, c.x}), max_x = std::max({a.x, b.x, c.x});
    if (max_x < 0.5 || min_x > width - 0.5 || max_y < 0.5 || min_y > height - 0.5) continue;
    // Rows whose centres y + 0.5 lie in [min_y, max_y].
    const int y0 = std::max(0, static_cast<int>(std::ceil(min_y - 0.5)));
    const int y1 = std::min(height - 1, static_cast<int>(std::floor(max_y - 0.5)));
    if (y1 < y0) continue;
    for (int band = y0 / kBandRows; band <= y1 / kBandRows; ++band) {
      binned[band].push_back(static_cast<std::int32_t>(t));
    }
  }
  tk::core::ParallelFor(0, bands, [&](std::int64_t band) {
    const int band_y0 = static_cast<int>(band) * kBandRows;
    const int band_y1 = std::min(height - 1, band_y0 + kBandRows - 1);
    for (const std::int32_t t : binned[band]) {
      const ProjectedVertex& a = vertices[triangles[t][0]];
      const ProjectedVertex& b = vertices[triangles[t][1]];
      const ProjectedVertex& c = vertices[triangles[t][2]];
      const double area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
      if (std::abs(area) < 1e-12) continue;
      const double inv_area = 1.0 / area;
      const double min_y = std::min({a.y, b.y, c.y}), max_y = std::max({a.y, b.y, c.y});
      const double min_x = std::min({a.x, b.x, c.x}), max_x = std::max({a.x, b.x, c.x});
      const int y0 = std::max(band_y0, static_cast<int>(std::ceil(min_y - 0.5)));
      const int y1 = std::min(band_y1, static_cast<int>(std::floor(max_y - 0.5)));
      const int x0 = std::max(0, static_cast<int>(std::ceil(min_x - 0.5)));
      const int x1 = std::min(width - 1, static_cast<int>(std::floor(max_x - 0.5)));
      const double iza = 1.0 / a.depth, izb = 1.0 / b.depth, izc = 1.0 / c.depth;
      for (int y = y0; y <= y1; ++y) {
        const double py = y + 0.5;
        for (int x = x0; x <= x1; ++x) {
          const double px = x + 0.5;
          // Screen-space barycentrics (sign-normalised by the area).
          const double l1 = ((px - a.x) * (c.y - a.y) - (py - a.y) * (c.x - a.x)) * inv_area;
          const double l2 = ((b.x - a.x) * (py - a.y) - (b.y - a.y) * (px - a.x)) * inv_area;
          const double l0 = 1.0 - l1 - l2;
          if (l0 < 0.0 || l1 < 0.0 || l2 < 0.0) continue;
          const double inv_z = l0 * iza + l1 * izb + l2 * izc;
          const double z = 1.0 / inv_z;
          const std::size_t i = out.Index(x, y);
          if (!(z < out.depth[i])) continue;
          out.depth[i] = static_cast<float>(z);
          out.triangle[i] = t;
          out.w1[i] = static_cast<float>(l1 * izb * z);
          out.w2[i] = static_cast<float>(l2 * izc * z);
        }
      }
    }
  });
  return out;
}

}  // namespace tk::synth
