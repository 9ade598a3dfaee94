#include "tk/synth/tunnel_centreline.hpp"

#include <cmath>
#include <limits>
#include <sstream>

#include "tk/core/error.hpp"

namespace tk::synth {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::vector<std::string> SplitColon(const std::string& text) {
  std::vector<std::string> parts;
  std::stringstream in(text);
  std::string part;
  while (std::getline(in, part, ':')) parts.push_back(part);
  return parts;
}

double ParsePositive(const std::string& word, const std::string& text) {
  char* end = nullptr;
  const double value = std::strtod(word.c_str(), &end);
  if (word.empty() || *end != '\0' || !std::isfinite(value) || value <= 0.0) {
    throw UsageError("centreline segment '" + text + "': '" + word +
                     "' is not a positive number");
  }
  return value;
}

}  // namespace

CentrelineSegment CentrelineSegment::Parse(const std::string& text) {
  const auto parts = SplitColon(text);
  CentrelineSegment segment;
  if (parts.size() == 2 && parts[0] == "straight") {
    segment.kind = Kind::kStraight;
    segment.length_m = ParsePositive(parts[1], text);
    return segment;
  }
  if (parts.size() == 3 && (parts[0] == "left" || parts[0] == "right")) {
    segment.kind = parts[0] == "left" ? Kind::kLeft : Kind::kRight;
    segment.radius_m = ParsePositive(parts[1], text);
    const double angle_deg = ParsePositive(parts[2], text);
    if (angle_deg > 360.0) throw UsageError("centreline segment '" + text + "': turn > 360 deg");
    segment.length_m = segment.radius_m * angle_deg * kPi / 180.0;
    return segment;
  }
  throw UsageError("centreline segment '" + text +
                   "': expected straight:LENGTH_M, left:RADIUS_M:ANGLE_DEG or "
                   "right:RADIUS_M:ANGLE_DEG");
}

std::string CentrelineSegment::ToString() const {
  std::ostringstream out;
  out.precision(10);
  if (kind == Kind::kStraight) {
    out << "straight:" << length_m;
  } else {
    out << (kind == Kind::kLeft ? "left:" : "right:") << radius_m << ':'
        << length_m / radius_m * 180.0 / kPi;
  }
  return out.str();
}

Centreline::Centreline(std::vector<CentrelineSegment> segments, const Eigen::Vector3d& start,
                       double heading_deg)
    : segments_(std::move(segments)), z_(start.z()) {
  if (segments_.empty()) throw UsageError("the centreline needs at least one segment");
  Eigen::Vector2d position = start.head<2>();
  double heading = heading_deg * kPi / 180.0;
  double s = 0.0;
  for (const auto& segment : segments_) {
    if (!(segment.length_m > 0.0) ||
        (segment.kind != CentrelineSegment::Kind::kStraight && !(segment.radius_m > 0.0))) {
      throw UsageError("centreline segment '" + segment.ToString() +
                       "': length and radius must be positive");
    }
    Piece piece;
    piece.segment = segment;
    piece.s0 = s;
    piece.start = position;
    piece.heading0 = heading;
    const Eigen::Vector2d left(-std::sin(heading), std::cos(heading));
    if (segment.kind == CentrelineSegment::Kind::kLeft) {
      piece.turn_centre = position + segment.radius_m * left;
    } else if (segment.kind == CentrelineSegment::Kind::kRight) {
      piece.turn_centre = position - segment.radius_m * left;
    }
    if (segment.kind != CentrelineSegment::Kind::kStraight) {
      max_curvature_ = std::max(max_curvature_, 1.0 / segment.radius_m);
    }
    pieces_.push_back(piece);
    const AlignmentPose end = PoseOnPiece(piece, segment.length_m);
    position = end.position.head<2>();
    heading = end.heading_rad;
    s += segment.length_m;
  }
  total_length_m_ = s;
}

AlignmentPose Centreline::PoseOnPiece(const Piece& piece, double ds) const {
  AlignmentPose pose;
  double heading = piece.heading0;
  Eigen::Vector2d p;
  switch (piece.segment.kind) {
    case CentrelineSegment::Kind::kStraight:
      p = piece.start + ds * Eigen::Vector2d(std::cos(heading), std::sin(heading));
      pose.curvature = 0.0;
      break;
    case CentrelineSegment::Kind::kLeft: {
      heading += ds / piece.segment.radius_m;
      // The turn centre is to the left: position = centre - R * left(heading).
      p = piece.turn_centre -
          piece.segment.radius_m * Eigen::Vector2d(-std::sin(heading), std::cos(heading));
      pose.curvature = 1.0 / piece.segment.radius_m;
      break;
    }
    case CentrelineSegment::Kind::kRight: {
      heading -= ds / piece.segment.radius_m;
      p = piece.turn_centre +
          piece.segment.radius_m * Eigen::Vector2d(-std::sin(heading), std::cos(heading));
      pose.curvature = -1.0 / piece.segment.radius_m;
      break;
    }
  }
  pose.heading_rad = heading;
  pose.position = Eigen::Vector3d(p.x(), p.y(), z_);
  pose.tangent = Eigen::Vector3d(std::cos(heading), std::sin(heading), 0.0);
  pose.right = Eigen::Vector3d(std::sin(heading), -std::cos(heading), 0.0);
  return pose;
}

AlignmentPose Centreline::PoseAt(double s) const {
  s = std::clamp(s, 0.0, total_length_m_);
  std::size_t k = pieces_.size() - 1;
  for (std::size_t i = 0; i + 1 < pieces_.size(); ++i) {
    if (s < pieces_[i + 1].s0) {
      k = i;
      break;
    }
  }
  return PoseOnPiece(pieces_[k], s - pieces_[k].s0);
}

Eigen::Vector3d Centreline::ToWorld(double s, double h, double v) const {
  const AlignmentPose pose = PoseAt(s);
  return pose.position + h * pose.right + Eigen::Vector3d(0.0, 0.0, v);
}

Eigen::Vector3d Centreline::FromWorld(const Eigen::Vector3d& point) const {
  const Eigen::Vector2d q = point.head<2>();
  double best_distance = std::numeric_limits<double>::infinity();
  Eigen::Vector3d best(0.0, 0.0, point.z() - z_);
  for (std::size_t i = 0; i < pieces_.size(); ++i) {
    const Piece& piece = pieces_[i];
    const double length = piece.segment.length_m;
    const bool first = i == 0;
    const bool last = i + 1 == pieces_.size();
    double ds = 0.0;
    if (piece.segment.kind == CentrelineSegment::Kind::kStraight) {
      const Eigen::Vector2d dir(std::cos(piece.heading0), std::sin(piece.heading0));
      ds = (q - piece.start).dot(dir);
    } else {
      const double sign = piece.segment.kind == CentrelineSegment::Kind::kLeft ? 1.0 : -1.0;
      const Eigen::Vector2d from_centre = q - piece.turn_centre;
      // Angle of the start point seen from the centre, and of q; the chainage grows with
      // sign * angle.
      const Eigen::Vector2d start_from_centre = piece.start - piece.turn_centre;
      const double a0 = std::atan2(start_from_centre.y(), start_from_centre.x());
      const double a = std::atan2(from_centre.y(), from_centre.x());
      double delta = sign * (a - a0);
      // Bring delta near the arc's range [0, length / R]: pick the 2 pi branch closest to it.
      const double span = length / piece.segment.radius_m;
      delta = std::remainder(delta - 0.5 * span, 2.0 * kPi) + 0.5 * span;
      ds = delta * piece.segment.radius_m;
    }
    if (!first) ds = std::max(ds, 0.0);
    if (!last) ds = std::min(ds, length);
    AlignmentPose pose;
    if (piece.segment.kind == CentrelineSegment::Kind::kStraight || (ds >= 0.0 && ds <= length)) {
      pose = PoseOnPiece(piece, ds);
    } else {
      // Beyond an end of an arc that ends the alignment: extend its end tangent.
      const double end = ds < 0.0 ? 0.0 : length;
      pose = PoseOnPiece(piece, end);
      pose.position += (ds - end) * pose.tangent;
    }
    const Eigen::Vector2d d = q - pose.position.head<2>();
    const double along = d.dot(pose.tangent.head<2>());
    const double distance = d.norm();
    if (distance < best_distance - 1e-12) {
      best_distance = distance;
      best = Eigen::Vector3d(piece.s0 + ds + along, d.dot(pose.right.head<2>()), point.z() - z_);
    }
  }
  return best;
}

}  // namespace tk::synth
