#include "tk/geometry/point_index.hpp"

#include <nanoflann.hpp>

namespace tk::geometry {
namespace {

struct PointsAdaptor {
  const std::vector<Eigen::Vector3d>& points;
  std::size_t kdtree_get_point_count() const { return points.size(); }
  double kdtree_get_pt(std::size_t i, std::size_t dim) const { return points[i][dim]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, PointsAdaptor>,
                                                 PointsAdaptor, 3, std::size_t>;
constexpr std::size_t kLeafSize = 16;

}  // namespace

struct PointIndex::Impl {
  explicit Impl(const std::vector<Eigen::Vector3d>& points)
      : adaptor{points}, tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(kLeafSize)) {
    tree.buildIndex();
  }
  PointsAdaptor adaptor;
  Tree tree;
};

PointIndex::PointIndex(const std::vector<Eigen::Vector3d>& points)
    : impl_(std::make_unique<Impl>(points)) {}

PointIndex::~PointIndex() = default;

std::size_t PointIndex::size() const { return impl_->adaptor.points.size(); }

void PointIndex::Radius(const Eigen::Vector3d& query, double radius, std::vector<int>* indices,
                        Order order) const {
  thread_local std::vector<std::pair<std::size_t, double>> found;  // reused: no allocation a query
  found.clear();
  nanoflann::SearchParams params;
  params.sorted = order == Order::kByDistance;
  // nanoflann's L2 adaptor works in squared distances.
  impl_->tree.radiusSearch(query.data(), radius * radius, found, params);
  indices->resize(found.size());
  for (std::size_t i = 0; i < found.size(); ++i) (*indices)[i] = static_cast<int>(found[i].first);
}

void PointIndex::Nearest(const Eigen::Vector3d& query, int k, std::vector<int>* indices,
                         std::vector<double>* squared_distances) const {
  const std::size_t n = std::min<std::size_t>(static_cast<std::size_t>(std::max(k, 0)), size());
  std::vector<std::size_t> idx(n);
  squared_distances->resize(n);
  if (n == 0) {
    indices->clear();
    return;
  }
  const std::size_t got =
      impl_->tree.knnSearch(query.data(), n, idx.data(), squared_distances->data());
  idx.resize(got);
  squared_distances->resize(got);
  indices->assign(idx.begin(), idx.end());
}

}  // namespace tk::geometry
