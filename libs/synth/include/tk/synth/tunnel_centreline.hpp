// The plan alignment of a synthetic tunnel: straight runs and circular arcs joined with a
// continuous heading, level (no grade). Chainage s is the arc length along the alignment from its
// start, in metres.
//
// Frames. The alignment lies in the local world frame (x east, y north, z up; the UTM-size offset
// of the scene is added only when points are written). At chainage s the section frame has
//   tangent t(s) = (cos psi, sin psi, 0)      psi = heading, counterclockwise from +x
//   right   r(s) = (sin psi, -cos psi, 0)     to the right looking along +t
//   up      z    = (0, 0, 1)
// and a point with section coordinates (h, v) (h to the right, v up) is A(s) + h r(s) + v z. The
// section plane at s is the plane normal to t(s), so (s, h, v) are curvilinear coordinates in
// which every swept object of the scene is an exact prism (see tunnel_scene.hpp).
//
// Curvature kappa is signed: positive for a left turn (heading increasing). Along a line at right
// offset h the length element is (1 + kappa h) ds.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace tk::synth {

struct CentrelineSegment {
  enum class Kind { kStraight, kLeft, kRight };
  Kind kind = Kind::kStraight;
  double length_m = 0.0;  // arc length along the alignment
  double radius_m = 0.0;  // arcs only

  // "straight:60", "left:40:90" (radius 40 m, 90 degrees of turn), "right:25:45".
  // Throws tk::UsageError naming the text when it does not parse or a value is not positive.
  static CentrelineSegment Parse(const std::string& text);
  std::string ToString() const;
};

// A point of the alignment with its frame.
struct AlignmentPose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // local world frame, floor-centre level
  Eigen::Vector3d tangent = Eigen::Vector3d::UnitX();
  Eigen::Vector3d right = -Eigen::Vector3d::UnitY();
  double heading_rad = 0.0;
  double curvature = 0.0;  // 1/m, + left
};

class Centreline {
 public:
  // Starts at `start` heading `heading_deg` (counterclockwise from +x). Throws tk::UsageError for
  // an empty list or a segment with a non-positive length or radius.
  Centreline(std::vector<CentrelineSegment> segments, const Eigen::Vector3d& start,
             double heading_deg);

  double length() const { return total_length_m_; }
  const std::vector<CentrelineSegment>& segments() const { return segments_; }
  // Largest |kappa| over the segments (0 for all-straight alignments).
  double max_curvature() const { return max_curvature_; }

  // Pose at chainage s, clamped to [0, length()].
  AlignmentPose PoseAt(double s) const;
  // World point of curvilinear coordinates (s, h, v).
  Eigen::Vector3d ToWorld(double s, double h, double v) const;
  // Curvilinear coordinates (s, h, v) of a world point: the foot of the perpendicular on the
  // nearest segment in plan. Exact for points within a turn radius of the alignment; s may fall
  // outside [0, length()] beyond the ends (the end tangents are extended).
  Eigen::Vector3d FromWorld(const Eigen::Vector3d& point) const;

 private:
  struct Piece {
    CentrelineSegment segment;
    double s0 = 0.0;
    Eigen::Vector2d start;
    double heading0 = 0.0;
    Eigen::Vector2d turn_centre;  // arcs
  };
  AlignmentPose PoseOnPiece(const Piece& piece, double ds) const;

  std::vector<CentrelineSegment> segments_;
  std::vector<Piece> pieces_;
  double z_ = 0.0;
  double total_length_m_ = 0.0;
  double max_curvature_ = 0.0;
};

}  // namespace tk::synth
