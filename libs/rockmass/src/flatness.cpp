#include "tk/rockmass/flatness.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "tk/core/error.hpp"

namespace tk::rockmass {
namespace {

// Area-weighted median: the value where the cumulative area reaches half the total.
double WeightedMedian(const std::vector<double>& values, const std::vector<double>& weights) {
  std::vector<std::size_t> order(values.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return values[a] < values[b]; });
  const double half = 0.5 * std::accumulate(weights.begin(), weights.end(), 0.0);
  double cumulative = 0;
  for (auto i : order) {
    cumulative += weights[i];
    if (cumulative >= half) return values[i];
  }
  return order.empty() ? 0.0 : values[order.back()];
}

FlatnessChange Change(const std::string& name, double before, double after) {
  FlatnessChange c;
  c.name = name;
  c.before = before;
  c.after = after;
  c.absolute_change = after - before;
  c.relative_change = before != 0 ? (after - before) / before : 0.0;
  return c;
}

}  // namespace

bool FlatnessOptions::Check(std::string* why) const {
  if (names.size() != thresholds.size() + 1) {
    *why = "--class-names needs one name more than --classes has thresholds (" +
           std::to_string(thresholds.size() + 1) + " names for " +
           std::to_string(thresholds.size()) + " thresholds)";
    return false;
  }
  for (std::size_t i = 0; i < thresholds.size(); ++i) {
    if (!std::isfinite(thresholds[i]) || (i > 0 && thresholds[i] <= thresholds[i - 1])) {
      *why = "--classes thresholds must be finite and strictly ascending";
      return false;
    }
  }
  if (!std::isfinite(high_threshold)) {
    *why = "--high must be a finite number";
    return false;
  }
  if (histogram_bins < 1) {
    *why = "--histogram-bins must be >= 1";
    return false;
  }
  return true;
}

FlatnessResult ClassifyFlatness(const std::vector<double>& face_values,
                                const std::vector<double>& face_areas,
                                const FlatnessOptions& options) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(why);
  if (face_values.size() != face_areas.size()) {
    throw Error("curvature has " + std::to_string(face_values.size()) + " face values for " +
                std::to_string(face_areas.size()) + " faces");
  }
  FlatnessResult r;
  r.high_threshold = options.high_threshold;
  const std::size_t nc = options.thresholds.size() + 1;
  for (std::size_t c = 0; c < nc; ++c) {
    FlatnessClass cls;
    cls.name = options.names[c];
    cls.lower = c == 0 ? 0.0 : options.thresholds[c - 1];
    cls.upper = c + 1 < nc ? options.thresholds[c] : std::numeric_limits<double>::infinity();
    r.classes.push_back(cls);
  }
  std::vector<double> abs_values(face_values.size());
  r.face_class.assign(face_values.size(), -1);
  r.high_mask.assign(face_values.size(), 0);
  double high_area = 0;
  for (std::size_t f = 0; f < face_values.size(); ++f) {
    const double k = std::abs(face_values[f]);
    if (!std::isfinite(k)) throw Error("face " + std::to_string(f) + " has a non-finite curvature");
    abs_values[f] = k;
    if (face_areas[f] <= 0) continue;
    const auto c = static_cast<int>(
        std::upper_bound(options.thresholds.begin(), options.thresholds.end(), k) -
        options.thresholds.begin());
    r.face_class[f] = c;
    r.classes[c].area_m2 += face_areas[f];
    ++r.classes[c].faces;
    r.total_area_m2 += face_areas[f];
    if (k >= options.high_threshold) {
      r.high_mask[f] = 1;
      high_area += face_areas[f];
    }
  }
  if (!(r.total_area_m2 > 0)) throw Error("the mesh has no face with a positive area");
  for (auto& cls : r.classes) cls.share = cls.area_m2 / r.total_area_m2;
  r.high_ratio = high_area / r.total_area_m2;

  auto& s = r.statistics;
  double sum = 0, sum2 = 0;
  s.min = std::numeric_limits<double>::infinity();
  s.max = 0;
  for (std::size_t f = 0; f < abs_values.size(); ++f) {
    if (face_areas[f] <= 0) continue;
    sum += face_areas[f] * abs_values[f];
    sum2 += face_areas[f] * abs_values[f] * abs_values[f];
    s.min = std::min(s.min, abs_values[f]);
    s.max = std::max(s.max, abs_values[f]);
  }
  s.mean = sum / r.total_area_m2;
  s.std_dev = std::sqrt(std::max(0.0, sum2 / r.total_area_m2 - s.mean * s.mean));
  s.median = WeightedMedian(abs_values, face_areas);
  s.max_minus_mean = s.max - s.mean;

  r.histogram.lower = 0;
  r.histogram.upper = s.max > 0 ? s.max : 1.0;
  r.histogram.area_share.assign(options.histogram_bins, 0.0);
  const double width = (r.histogram.upper - r.histogram.lower) / options.histogram_bins;
  for (std::size_t f = 0; f < abs_values.size(); ++f) {
    if (face_areas[f] <= 0) continue;
    const int bin = std::min(options.histogram_bins - 1, static_cast<int>(abs_values[f] / width));
    r.histogram.area_share[bin] += face_areas[f] / r.total_area_m2;
  }
  return r;
}

FlatnessComparison CompareFlatness(const FlatnessSummary& before, const FlatnessSummary& after) {
  if (before.classes.size() != after.classes.size()) {
    throw Error("the two runs have different numbers of flatness classes (" +
                std::to_string(before.classes.size()) + " and " +
                std::to_string(after.classes.size()) + "); use the same --classes for both");
  }
  FlatnessComparison out;
  for (std::size_t c = 0; c < before.classes.size(); ++c) {
    const auto& b = before.classes[c];
    const auto& a = after.classes[c];
    if (b.lower != a.lower || b.upper != a.upper) {
      throw Error("flatness class '" + b.name + "' has different bounds in the two runs; "
                  "use the same --classes for both");
    }
    out.classes.push_back(Change(b.name, b.share, a.share));
  }
  if (before.high_threshold != after.high_threshold) {
    throw Error("the two runs used different --high thresholds (" +
                std::to_string(before.high_threshold) + " and " +
                std::to_string(after.high_threshold) + ")");
  }
  out.high_ratio = Change("high_curvature_ratio", before.high_ratio, after.high_ratio);
  out.mean = Change("mean", before.statistics.mean, after.statistics.mean);
  out.median = Change("median", before.statistics.median, after.statistics.median);
  out.std_dev = Change("std_dev", before.statistics.std_dev, after.statistics.std_dev);
  out.max = Change("max", before.statistics.max, after.statistics.max);
  return out;
}

}  // namespace tk::rockmass
