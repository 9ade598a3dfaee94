#include "tk/synth/tunnel_preview.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "tk/core/error.hpp"

namespace tk::synth {
namespace {

// BGR colours per TunnelClass.
const cv::Vec3b kPalette[kTunnelClassCount] = {
    {170, 170, 170}, {90, 110, 140}, {60, 60, 230}, {60, 140, 210}, {40, 220, 240},
    {60, 200, 60},   {240, 120, 60}, {200, 60, 200}, {220, 220, 60}};
constexpr double kAlbedo[kTunnelClassCount] = {0.45, 0.35, 0.85, 0.4, 0.75, 0.15, 0.6, 0.55, 0.8};

struct Canvas {
  int width = 0;
  int height = 0;
  std::vector<float> depth;
  cv::Mat image;
  Canvas(int w, int h)
      : width(w), height(h), depth(static_cast<std::size_t>(w) * h, std::numeric_limits<float>::max()),
        image(h, w, CV_8UC3, cv::Scalar(30, 24, 20)) {}
  void Splat(int x, int y, int radius, float z, const cv::Vec3b& colour) {
    for (int dy = -radius; dy <= radius; ++dy) {
      for (int dx = -radius; dx <= radius; ++dx) {
        const int px = x + dx;
        const int py = y + dy;
        if (px < 0 || py < 0 || px >= width || py >= height) continue;
        float& d = depth[static_cast<std::size_t>(py) * width + px];
        if (z < d) {
          d = z;
          image.at<cv::Vec3b>(py, px) = colour;
        }
      }
    }
  }
};

}  // namespace

struct TunnelPreview::Impl {
  // Plan: x, y of the local frame, looking down; points above the cut are left out.
  Eigen::Vector2d lower;
  double plan_scale = 1.0;  // px per m
  double z_cut = 0.0;
  Canvas plan{1, 1};
  // View: a pinhole at the tunnel start looking along the first tangent.
  Eigen::Matrix3d view_from_world = Eigen::Matrix3d::Identity();
  Eigen::Vector3d eye = Eigen::Vector3d::Zero();
  double focal = 600.0;
  Canvas view{1200, 800};
};

TunnelPreview::TunnelPreview(const TunnelScene& scene, int width_px) : impl_(std::make_unique<Impl>()) {
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::max());
  Eigen::Vector2d hi = -lo;
  const double reach = 0.5 * scene.profile().options().width_m + 1.0;
  for (double s = 0.0; s <= scene.length(); s += 0.5) {
    const AlignmentPose pose = scene.centreline().PoseAt(s);
    for (const double side : {-reach, reach}) {
      const Eigen::Vector2d p = (pose.position + side * pose.right).head<2>();
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  }
  impl_->lower = lo;
  impl_->plan_scale = width_px / (hi.x() - lo.x());
  const int height_px = std::max(64, static_cast<int>(std::ceil((hi.y() - lo.y()) * impl_->plan_scale)));
  impl_->plan = Canvas(width_px, height_px);
  impl_->z_cut = scene.profile().options().height_m * 0.55;
  const AlignmentPose start = scene.centreline().PoseAt(0.0);
  impl_->eye = start.position + Eigen::Vector3d(0, 0, 0.6 * scene.profile().options().height_m) -
               1.0 * start.tangent;
  // Camera axes: x right, y down, z forward (looking along the tangent, 8 degrees down).
  const Eigen::Vector3d forward =
      (start.tangent - 0.14 * Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d down = forward.cross(right);
  impl_->view_from_world.row(0) = right.transpose();
  impl_->view_from_world.row(1) = down.transpose();
  impl_->view_from_world.row(2) = forward.transpose();
  impl_->focal = 0.5 * impl_->view.width / std::tan(0.5 * 95.0 * 3.14159265358979 / 180.0);
}

TunnelPreview::~TunnelPreview() = default;

void TunnelPreview::Add(const io::PointCloud& chunk) {
  const auto* cls = chunk.FindField("class");
  const auto* intensity = chunk.FindField("intensity");
  if (!cls || !intensity) throw Error("tunnel preview: the chunk lacks class/intensity fields");
  Impl& m = *impl_;
  for (std::size_t i = 0; i < chunk.size(); ++i) {
    const Eigen::Vector3d& p = chunk.positions[i];
    const int c = static_cast<int>(cls->values[i]);
    const double shade =
        std::clamp(intensity->values[i] / 65535.0 / kAlbedo[c], 0.25, 1.0);
    const cv::Vec3b base = kPalette[c];
    const cv::Vec3b colour(static_cast<uchar>(base[0] * shade), static_cast<uchar>(base[1] * shade),
                           static_cast<uchar>(base[2] * shade));
    if (p.z() < m.z_cut) {
      const int x = static_cast<int>((p.x() - m.lower.x()) * m.plan_scale);
      const int y = m.plan.height - 1 - static_cast<int>((p.y() - m.lower.y()) * m.plan_scale);
      m.plan.Splat(x, y, 0, static_cast<float>(-p.z()), colour);
    }
    const Eigen::Vector3d q = m.view_from_world * (p - m.eye);
    if (q.z() > 0.3) {
      const int x = static_cast<int>(m.focal * q.x() / q.z() + 0.5 * m.view.width);
      const int y = static_cast<int>(m.focal * q.y() / q.z() + 0.5 * m.view.height);
      const int radius = q.z() < 4.0 ? 2 : (q.z() < 12.0 ? 1 : 0);
      m.view.Splat(x, y, radius, static_cast<float>(q.z()), colour);
    }
  }
}

void TunnelPreview::Write(const std::filesystem::path& plan_path,
                          const std::filesystem::path& view_path) const {
  if (!cv::imwrite(plan_path.string(), impl_->plan.image)) {
    throw Error("cannot write " + plan_path.string());
  }
  if (!cv::imwrite(view_path.string(), impl_->view.image)) {
    throw Error("cannot write " + view_path.string());
  }
}

}  // namespace tk::synth
