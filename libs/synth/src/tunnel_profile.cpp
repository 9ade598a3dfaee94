#include "tk/synth/tunnel_profile.hpp"

#include <cmath>
#include <limits>

#include "tk/core/error.hpp"

namespace tk::synth {
namespace {

constexpr double kPi = 3.14159265358979323846;

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// Position of angle a within the counterclockwise range [a0, a1] as a fraction; values outside
// [0, 1] mean outside the range (a0 < a1, a1 - a0 < 2 pi).
double AngleFraction(double a, double a0, double a1) {
  double d = a - a0;
  d -= 2.0 * kPi * std::floor(d / (2.0 * kPi));
  const double span = a1 - a0;
  if (d > span) {
    // Either past the end or before the start: report the nearer side.
    const double past = d - span;
    const double before = 2.0 * kPi - d;
    return past < before ? 1.0 + past / span : -before / span;
  }
  return d / span;
}

}  // namespace

const char* ProfileShapeName(ProfileShape shape) {
  switch (shape) {
    case ProfileShape::kHorseshoe: return "horseshoe";
    case ProfileShape::kArched: return "arched";
    case ProfileShape::kRectangular: return "rectangular";
    case ProfileShape::kCircular: return "circular";
  }
  return "?";
}

ProfileShape ProfileShapeFromName(const std::string& name) {
  if (name == "horseshoe") return ProfileShape::kHorseshoe;
  if (name == "arched") return ProfileShape::kArched;
  if (name == "rectangular") return ProfileShape::kRectangular;
  if (name == "circular") return ProfileShape::kCircular;
  throw UsageError("unknown profile shape '" + name +
                   "' (expected horseshoe, arched, rectangular or circular)");
}

bool ProfileOptions::Check(std::string* why) const {
  auto fail = [&](const std::string& text) {
    if (why) *why = text;
    return false;
  };
  if (!(width_m >= 1.0 && width_m <= 20.0)) return fail("profile width must be in [1, 20] m");
  if (!(height_m >= 1.0 && height_m <= 20.0)) return fail("profile height must be in [1, 20] m");
  const double r = 0.5 * width_m;
  switch (shape) {
    case ProfileShape::kRectangular: break;
    case ProfileShape::kArched:
      if (!(arch_rise_m > 0.0 && arch_rise_m <= r)) {
        return fail("arched profile: arch rise must be in (0, width/2]");
      }
      if (!(height_m - arch_rise_m > 0.2)) {
        return fail("arched profile: height must exceed the arch rise by more than 0.2 m");
      }
      break;
    case ProfileShape::kHorseshoe: {
      const double springline = height_m - r;
      if (!(springline > 0.2 && springline < std::sqrt(3.0) * r - 0.2)) {
        return fail("horseshoe profile: height - width/2 must be in (0.2, 1.73 width/2 - 0.2) m "
                    "so that the side arcs reach a floor");
      }
      break;
    }
    case ProfileShape::kCircular:
      if (!(height_m > r + 0.1 && height_m < 2.0 * r - 0.1)) {
        return fail("circular profile: height must be in (width/2 + 0.1, width - 0.1) m "
                    "(the floor chord cuts the circle below its centre)");
      }
      break;
  }
  return true;
}

void DesignProfile::AddLine(const Eigen::Vector2d& a, const Eigen::Vector2d& b, bool floor) {
  ProfilePiece piece;
  piece.kind = ProfilePiece::Kind::kLine;
  piece.floor = floor;
  piece.a = a;
  piece.b = b;
  piece.u0 = perimeter_;
  piece.length = (b - a).norm();
  perimeter_ += piece.length;
  if (floor) floor_length_ += piece.length;
  pieces_.push_back(piece);
}

void DesignProfile::AddArc(const Eigen::Vector2d& centre, double radius, double angle0,
                           double angle1) {
  ProfilePiece piece;
  piece.kind = ProfilePiece::Kind::kArc;
  piece.centre = centre;
  piece.radius = radius;
  piece.angle0 = angle0;
  piece.angle1 = angle1;
  piece.a = centre + radius * Eigen::Vector2d(std::cos(angle0), std::sin(angle0));
  piece.b = centre + radius * Eigen::Vector2d(std::cos(angle1), std::sin(angle1));
  piece.u0 = perimeter_;
  piece.length = radius * (angle1 - angle0);
  perimeter_ += piece.length;
  pieces_.push_back(piece);
}

DesignProfile::DesignProfile(const ProfileOptions& options) : options_(options) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(why);
  const double w = options.width_m;
  const double hgt = options.height_m;
  const double r = 0.5 * w;
  switch (options.shape) {
    case ProfileShape::kRectangular:
      AddLine({0, 0}, {r, 0}, true);
      AddLine({r, 0}, {r, hgt}, false);
      AddLine({r, hgt}, {-r, hgt}, false);
      AddLine({-r, hgt}, {-r, 0}, false);
      AddLine({-r, 0}, {0, 0}, true);
      break;
    case ProfileShape::kArched: {
      const double f = options.arch_rise_m;
      const double springline = hgt - f;
      const double radius = (r * r + f * f) / (2.0 * f);
      const Eigen::Vector2d centre(0.0, hgt - radius);
      const double a0 = std::atan2(springline - centre.y(), r);
      AddLine({0, 0}, {r, 0}, true);
      AddLine({r, 0}, {r, springline}, false);
      AddArc(centre, radius, a0, kPi - a0);
      AddLine({-r, springline}, {-r, 0}, false);
      AddLine({-r, 0}, {0, 0}, true);
      break;
    }
    case ProfileShape::kHorseshoe: {
      const double springline = hgt - r;
      const double phi0 = -std::asin(springline / (2.0 * r));
      const double half_floor = -r + 2.0 * r * std::cos(phi0);
      AddLine({0, 0}, {half_floor, 0}, true);
      AddArc({-r, springline}, 2.0 * r, phi0, 0.0);
      AddArc({0, springline}, r, 0.0, kPi);
      AddArc({r, springline}, 2.0 * r, kPi, kPi - phi0);
      AddLine({-half_floor, 0}, {0, 0}, true);
      break;
    }
    case ProfileShape::kCircular: {
      const double cv = hgt - r;
      const double half_floor = std::sqrt(r * r - cv * cv);
      const double a0 = std::atan2(-cv, half_floor);
      AddLine({0, 0}, {half_floor, 0}, true);
      AddArc({0, cv}, r, a0, kPi - a0);
      AddLine({-half_floor, 0}, {0, 0}, true);
      break;
    }
  }
  junctions_ = {pieces_.front().length, perimeter_ - pieces_.back().length};
}

ProfilePoint DesignProfile::At(double u) const {
  u -= perimeter_ * std::floor(u / perimeter_);
  std::size_t k = pieces_.size() - 1;
  for (std::size_t i = 0; i + 1 < pieces_.size(); ++i) {
    if (u < pieces_[i + 1].u0) {
      k = i;
      break;
    }
  }
  const ProfilePiece& piece = pieces_[k];
  const double t = std::clamp(u - piece.u0, 0.0, piece.length);
  ProfilePoint out;
  out.piece = static_cast<int>(k);
  out.floor = piece.floor;
  if (piece.kind == ProfilePiece::Kind::kLine) {
    out.tangent = (piece.b - piece.a) / piece.length;
    out.point = piece.a + t * out.tangent;
  } else {
    const double angle = piece.angle0 + t / piece.radius;
    const Eigen::Vector2d radial(std::cos(angle), std::sin(angle));
    out.point = piece.centre + piece.radius * radial;
    out.tangent = Eigen::Vector2d(-radial.y(), radial.x());
  }
  out.inward = Eigen::Vector2d(-out.tangent.y(), out.tangent.x());
  return out;
}

ProfileClosest DesignProfile::Closest(const Eigen::Vector2d& q) const {
  ProfileClosest best;
  double best_distance = std::numeric_limits<double>::infinity();
  Eigen::Vector2d best_point = Eigen::Vector2d::Zero();
  for (const auto& piece : pieces_) {
    double t = 0.0;
    Eigen::Vector2d foot;
    if (piece.kind == ProfilePiece::Kind::kLine) {
      const Eigen::Vector2d dir = (piece.b - piece.a) / piece.length;
      t = std::clamp((q - piece.a).dot(dir), 0.0, piece.length);
      foot = piece.a + t * dir;
    } else {
      const Eigen::Vector2d d = q - piece.centre;
      const double angle = std::atan2(d.y(), d.x());
      const double fraction = std::clamp(AngleFraction(angle, piece.angle0, piece.angle1), 0.0, 1.0);
      t = fraction * piece.length;
      const double a = piece.angle0 + t / piece.radius;
      foot = piece.centre + piece.radius * Eigen::Vector2d(std::cos(a), std::sin(a));
    }
    const double distance = (q - foot).norm();
    if (distance < best_distance) {
      best_distance = distance;
      best.u = piece.u0 + t;
      best.floor = piece.floor;
      best_point = foot;
    }
  }
  // Sign: the section is convex, so q is outside iff it lies on the outer side of the closest
  // piece's tangent line (or beyond a corner, where the offset from the corner tells).
  const ProfilePoint at = At(best.u);
  const Eigen::Vector2d offset = q - best_point;
  double side = -offset.dot(at.inward);
  if (std::abs(side) < 1e-12 * (1.0 + best_distance) && best_distance > 0.0) {
    side = -offset.dot((centre() - best_point).normalized());
  }
  best.signed_distance = side >= 0.0 ? best_distance : -best_distance;
  return best;
}

double DesignProfile::RayHitU(double angle_rad) const {
  const Eigen::Vector2d c = centre();
  const Eigen::Vector2d dir(std::cos(angle_rad), std::sin(angle_rad));
  double best_t = std::numeric_limits<double>::infinity();
  double best_u = 0.0;
  for (const auto& piece : pieces_) {
    if (piece.kind == ProfilePiece::Kind::kLine) {
      const Eigen::Vector2d e = piece.b - piece.a;
      const double denom = Cross(dir, e);
      if (std::abs(denom) < 1e-15) continue;
      const Eigen::Vector2d w = piece.a - c;
      const double t = Cross(w, e) / denom;
      const double along = Cross(w, dir) / denom;
      if (t > 0.0 && along >= -1e-12 && along <= 1.0 + 1e-12 && t < best_t) {
        best_t = t;
        best_u = piece.u0 + std::clamp(along, 0.0, 1.0) * piece.length;
      }
    } else {
      const Eigen::Vector2d w = c - piece.centre;
      const double b = w.dot(dir);
      const double disc = b * b - (w.squaredNorm() - piece.radius * piece.radius);
      if (disc < 0.0) continue;
      for (const double t : {-b + std::sqrt(disc), -b - std::sqrt(disc)}) {
        if (!(t > 0.0) || t >= best_t) continue;
        const Eigen::Vector2d p = c + t * dir - piece.centre;
        const double fraction = AngleFraction(std::atan2(p.y(), p.x()), piece.angle0, piece.angle1);
        if (fraction < -1e-9 || fraction > 1.0 + 1e-9) continue;
        best_t = t;
        best_u = piece.u0 + std::clamp(fraction, 0.0, 1.0) * piece.length;
      }
    }
  }
  return best_u;
}

double DesignProfile::RoofHeightAt(double h) const {
  // Bisection on the polar angle so that the hit lies at lateral position h (the upper half of a
  // convex section is a graph over h).
  double lo = 0.0;
  double hi = kPi;
  for (int i = 0; i < 80; ++i) {
    const double mid = 0.5 * (lo + hi);
    const double hit_h = At(RayHitU(mid)).point.x();
    if (hit_h > h) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return At(RayHitU(0.5 * (lo + hi))).point.y();
}

double DesignProfile::WallOffsetAt(double v, int side) const {
  // Polar bisection from the centre towards the side; the section is convex.
  double lo = side > 0 ? -0.5 * kPi : 0.5 * kPi;
  double hi = side > 0 ? 0.5 * kPi : 1.5 * kPi;
  for (int i = 0; i < 80; ++i) {
    const double mid = 0.5 * (lo + hi);
    const double hit_v = At(RayHitU(mid)).point.y();
    const bool below = hit_v < v;
    if ((side > 0) == below) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return At(RayHitU(0.5 * (lo + hi))).point.x();
}

}  // namespace tk::synth
