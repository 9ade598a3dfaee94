#include "tk/synth/section_shape.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace tk::synth {
namespace {

constexpr double kPi = 3.14159265358979323846;

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// Angle offset of `a` past angle0 in [0, 2 pi).
double AngleFrom(double a, double angle0) {
  double d = a - angle0;
  return d - 2.0 * kPi * std::floor(d / (2.0 * kPi));
}

double SegmentDistance(const Eigen::Vector2d& q, const Eigen::Vector2d& a,
                       const Eigen::Vector2d& b) {
  const Eigen::Vector2d e = b - a;
  const double t = std::clamp((q - a).dot(e) / e.squaredNorm(), 0.0, 1.0);
  return (q - (a + t * e)).norm();
}

// Crossings of the segment a + t (b - a) with a circle; t values appended.
void CircleCrossings(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                     const Eigen::Vector2d& centre, double radius, std::vector<double>* ts) {
  const Eigen::Vector2d d = b - a;
  const Eigen::Vector2d w = a - centre;
  const double qa = d.squaredNorm();
  if (qa <= 0.0) return;
  const double qb = w.dot(d);
  const double qc = w.squaredNorm() - radius * radius;
  const double disc = qb * qb - qa * qc;
  if (disc <= 0.0) return;
  const double root = std::sqrt(disc);
  ts->push_back((-qb - root) / qa);
  ts->push_back((-qb + root) / qa);
}

// Crossing of the segment a + t (b - a) with the segment p q (if any).
void SegmentCrossing(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& p,
                     const Eigen::Vector2d& q, std::vector<double>* ts) {
  const Eigen::Vector2d d = b - a;
  const Eigen::Vector2d e = q - p;
  const double denom = Cross(d, e);
  if (std::abs(denom) < 1e-300) return;
  const Eigen::Vector2d w = p - a;
  const double t = Cross(w, e) / denom;
  const double along = Cross(w, d) / denom;
  if (along >= 0.0 && along <= 1.0) ts->push_back(t);
}

}  // namespace

SectionShape SectionShape::Circle(const Eigen::Vector2d& centre, double radius) {
  SectionShape shape;
  shape.kind_ = Kind::kCircle;
  shape.centre_ = centre;
  shape.radius_ = radius;
  shape.Finish();
  return shape;
}

SectionShape SectionShape::Box(double h0, double v0, double h1, double v1) {
  return Polygon({{h0, v0}, {h1, v0}, {h1, v1}, {h0, v1}});
}

SectionShape SectionShape::Polygon(std::vector<Eigen::Vector2d> vertices_ccw) {
  SectionShape shape;
  shape.kind_ = Kind::kPolygon;
  shape.vertices_ = std::move(vertices_ccw);
  shape.Finish();
  return shape;
}

SectionShape SectionShape::AnnularSector(const Eigen::Vector2d& centre, double inner,
                                         double outer, double angle0, double angle1) {
  SectionShape shape;
  shape.kind_ = Kind::kAnnularSector;
  shape.centre_ = centre;
  shape.inner_radius_ = inner;
  shape.radius_ = outer;
  shape.angle0_ = angle0;
  shape.angle1_ = angle1;
  // The four corners, for bounds and the radial edges.
  for (const double a : {angle0, angle1}) {
    const Eigen::Vector2d dir(std::cos(a), std::sin(a));
    shape.vertices_.push_back(centre + inner * dir);
    shape.vertices_.push_back(centre + outer * dir);
  }
  shape.Finish();
  return shape;
}

void SectionShape::Finish() {
  switch (kind_) {
    case Kind::kCircle:
      perimeter_ = 2.0 * kPi * radius_;
      lower_ = centre_ - Eigen::Vector2d::Constant(radius_);
      upper_ = centre_ + Eigen::Vector2d::Constant(radius_);
      break;
    case Kind::kPolygon: {
      perimeter_ = 0.0;
      lower_ = upper_ = vertices_.front();
      for (std::size_t i = 0; i < vertices_.size(); ++i) {
        perimeter_ += (vertices_[(i + 1) % vertices_.size()] - vertices_[i]).norm();
        lower_ = lower_.cwiseMin(vertices_[i]);
        upper_ = upper_.cwiseMax(vertices_[i]);
      }
      break;
    }
    case Kind::kAnnularSector: {
      const double span = angle1_ - angle0_;
      perimeter_ = (radius_ + inner_radius_) * span + 2.0 * (radius_ - inner_radius_);
      lower_ = upper_ = vertices_.front();
      for (const auto& v : vertices_) {
        lower_ = lower_.cwiseMin(v);
        upper_ = upper_.cwiseMax(v);
      }
      // Extremes of the outer arc at the axis directions it passes.
      for (int k = -4; k <= 8; ++k) {
        const double a = 0.5 * kPi * k;
        if (a > angle0_ && a < angle1_) {
          const Eigen::Vector2d p = centre_ + radius_ * Eigen::Vector2d(std::cos(a), std::sin(a));
          lower_ = lower_.cwiseMin(p);
          upper_ = upper_.cwiseMax(p);
        }
      }
      break;
    }
  }
  bound_radius_ = 0.5 * (upper_ - lower_).norm();
}

bool SectionShape::Contains(const Eigen::Vector2d& q) const {
  switch (kind_) {
    case Kind::kCircle: return (q - centre_).squaredNorm() < radius_ * radius_;
    case Kind::kPolygon:
      for (std::size_t i = 0; i < vertices_.size(); ++i) {
        const Eigen::Vector2d& a = vertices_[i];
        const Eigen::Vector2d& b = vertices_[(i + 1) % vertices_.size()];
        if (Cross(b - a, q - a) <= 0.0) return false;
      }
      return true;
    case Kind::kAnnularSector: {
      const double r2 = (q - centre_).squaredNorm();
      if (r2 <= inner_radius_ * inner_radius_ || r2 >= radius_ * radius_) return false;
      const double a = std::atan2(q.y() - centre_.y(), q.x() - centre_.x());
      const double d = AngleFrom(a, angle0_);
      return d > 0.0 && d < angle1_ - angle0_;
    }
  }
  return false;
}

double SectionShape::SignedDistance(const Eigen::Vector2d& q) const {
  double distance = std::numeric_limits<double>::infinity();
  switch (kind_) {
    case Kind::kCircle: return (q - centre_).norm() - radius_;
    case Kind::kPolygon:
      for (std::size_t i = 0; i < vertices_.size(); ++i) {
        distance = std::min(distance,
                            SegmentDistance(q, vertices_[i], vertices_[(i + 1) % vertices_.size()]));
      }
      break;
    case Kind::kAnnularSector: {
      const Eigen::Vector2d d = q - centre_;
      const double r = d.norm();
      const double off = AngleFrom(std::atan2(d.y(), d.x()), angle0_);
      const bool in_range = off <= angle1_ - angle0_;
      if (in_range) {
        distance = std::min(std::abs(r - radius_), std::abs(r - inner_radius_));
      }
      distance = std::min(distance, SegmentDistance(q, vertices_[0], vertices_[1]));
      distance = std::min(distance, SegmentDistance(q, vertices_[2], vertices_[3]));
      if (!in_range) {
        for (const auto& v : vertices_) distance = std::min(distance, (q - v).norm());
      }
      break;
    }
  }
  return Contains(q) ? -distance : distance;
}

double SectionShape::FirstEntry(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
  // Quick rejection by the bounding circle.
  const Eigen::Vector2d c = bound_centre();
  if (SegmentDistance(c, a, b) >= bound_radius_) return -1.0;
  std::vector<double> ts;
  ts.reserve(8);
  switch (kind_) {
    case Kind::kCircle: {
      std::vector<double> roots;
      CircleCrossings(a, b, centre_, radius_, &roots);
      if (roots.size() < 2) return -1.0;
      // The chord (roots[0], roots[1]) is inside; it meets (0, 1) iff the intervals overlap.
      return roots[1] > 0.0 && roots[0] < 1.0 ? std::max(roots[0], 0.0) : -1.0;
    }
    case Kind::kPolygon: {
      // Cyrus-Beck clipping against the convex polygon.
      double t0 = 0.0;
      double t1 = 1.0;
      const Eigen::Vector2d d = b - a;
      for (std::size_t i = 0; i < vertices_.size(); ++i) {
        const Eigen::Vector2d& p = vertices_[i];
        const Eigen::Vector2d e = vertices_[(i + 1) % vertices_.size()] - p;
        // Inside: cross(e, x - p) > 0.
        const double num = Cross(e, a - p);
        const double den = Cross(e, d);
        if (den == 0.0) {
          if (num <= 0.0) return -1.0;
          continue;
        }
        const double t = -num / den;
        if (den > 0.0) {
          t0 = std::max(t0, t);
        } else {
          t1 = std::min(t1, t);
        }
        if (t0 >= t1) return -1.0;
      }
      return t1 - t0 > 1e-12 ? t0 : -1.0;
    }
    case Kind::kAnnularSector:
      CircleCrossings(a, b, centre_, radius_, &ts);
      CircleCrossings(a, b, centre_, inner_radius_, &ts);
      SegmentCrossing(a, b, vertices_[0], vertices_[1], &ts);
      SegmentCrossing(a, b, vertices_[2], vertices_[3], &ts);
      break;
  }
  ts.push_back(0.0);
  ts.push_back(1.0);
  std::sort(ts.begin(), ts.end());
  for (std::size_t i = 0; i + 1 < ts.size(); ++i) {
    const double lo = std::max(ts[i], 0.0);
    const double hi = std::min(ts[i + 1], 1.0);
    if (hi - lo <= 1e-12) continue;
    if (Contains(a + 0.5 * (lo + hi) * (b - a))) return lo;
  }
  return -1.0;
}

BoundaryPoint SectionShape::BoundaryAt(double t) const {
  t -= perimeter_ * std::floor(t / perimeter_);
  BoundaryPoint out;
  switch (kind_) {
    case Kind::kCircle: {
      const double a = t / radius_;
      out.outward = Eigen::Vector2d(std::cos(a), std::sin(a));
      out.point = centre_ + radius_ * out.outward;
      return out;
    }
    case Kind::kPolygon:
      for (std::size_t i = 0; i < vertices_.size(); ++i) {
        const Eigen::Vector2d& p = vertices_[i];
        const Eigen::Vector2d e = vertices_[(i + 1) % vertices_.size()] - p;
        const double length = e.norm();
        if (t <= length || i + 1 == vertices_.size()) {
          out.point = p + std::min(t, length) / length * e;
          out.outward = Eigen::Vector2d(e.y(), -e.x()) / length;
          return out;
        }
        t -= length;
      }
      return out;
    case Kind::kAnnularSector: {
      const double span = angle1_ - angle0_;
      const double outer_length = radius_ * span;
      const double radial = radius_ - inner_radius_;
      const double inner_length = inner_radius_ * span;
      if (t < outer_length) {
        const double a = angle0_ + t / radius_;
        out.outward = Eigen::Vector2d(std::cos(a), std::sin(a));
        out.point = centre_ + radius_ * out.outward;
        return out;
      }
      t -= outer_length;
      if (t < radial) {  // the radial edge at angle1, from outer to inner
        const Eigen::Vector2d dir(std::cos(angle1_), std::sin(angle1_));
        out.point = centre_ + (radius_ - t) * dir;
        out.outward = Eigen::Vector2d(-dir.y(), dir.x());
        return out;
      }
      t -= radial;
      if (t < inner_length) {
        const double a = angle1_ - t / inner_radius_;
        const Eigen::Vector2d dir(std::cos(a), std::sin(a));
        out.point = centre_ + inner_radius_ * dir;
        out.outward = -dir;
        return out;
      }
      t -= inner_length;
      const Eigen::Vector2d dir(std::cos(angle0_), std::sin(angle0_));
      out.point = centre_ + (inner_radius_ + std::min(t, radial)) * dir;
      out.outward = Eigen::Vector2d(dir.y(), -dir.x());
      return out;
    }
  }
  return out;
}

}  // namespace tk::synth
