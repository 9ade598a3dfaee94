#include "tk/sfm/reconstruction.hpp"

#include <algorithm>
#include <iterator>
#include <limits>
#include <numeric>

#include "tk/core/error.hpp"

namespace tk::sfm {
namespace {

// Keypoints of one image closer than this are one detection (its orientations).
constexpr double kSameKeypointPx = 0.5;

}  // namespace

std::size_t Track::NumObservations() const {
  return static_cast<std::size_t>(std::count(in_point.begin(), in_point.end(), 1));
}

const geometry::Camera& Reconstruction::CameraOf(const SfmImage& image) const {
  const auto it = cameras.find(image.camera_id);
  if (it == cameras.end()) {
    throw Error("image '" + image.name + "' refers to camera " + std::to_string(image.camera_id) +
                ", which the database does not hold");
  }
  return it->second;
}

std::size_t Reconstruction::NumRegistered() const {
  return static_cast<std::size_t>(std::count_if(
      images.begin(), images.end(), [](const SfmImage& image) { return image.registered; }));
}

std::size_t Reconstruction::NumPoints() const {
  return static_cast<std::size_t>(std::count_if(
      tracks.begin(), tracks.end(), [](const Track& track) { return track.triangulated; }));
}

void Reconstruction::ComputeNormalized() {
  for (SfmImage& image : images) {
    const geometry::Camera& camera = CameraOf(image);
    image.normalized.resize(image.keypoints.size());
    for (std::size_t k = 0; k < image.keypoints.size(); ++k) {
      const auto n = camera.TryCamFromImg(image.keypoints[k]);
      // A keypoint outside the invertible region of the distortion gets a NaN and never joins a
      // point (its residuals are skipped).
      image.normalized[k] =
          n ? *n : Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
    }
  }
}

TrackStats BuildTracks(Reconstruction* reconstruction) {
  Reconstruction& rec = *reconstruction;
  std::vector<int> offset(rec.images.size() + 1, 0);
  for (std::size_t i = 0; i < rec.images.size(); ++i) {
    offset[i + 1] = offset[i] + static_cast<int>(rec.images[i].keypoints.size());
  }
  const std::size_t num_nodes = static_cast<std::size_t>(offset.back());
  std::vector<int> image_of(num_nodes);
  for (std::size_t i = 0; i < rec.images.size(); ++i) {
    for (int n = offset[i]; n < offset[i + 1]; ++n) image_of[static_cast<std::size_t>(n)] = static_cast<int>(i);
  }
  std::vector<std::pair<int, int>> edges;
  std::vector<std::vector<int>> adjacency(num_nodes);
  for (const ImagePair& pair : rec.pairs) {
    const auto n1 = rec.images[static_cast<std::size_t>(pair.image1)].keypoints.size();
    const auto n2 = rec.images[static_cast<std::size_t>(pair.image2)].keypoints.size();
    for (const io::ColmapMatch& m : pair.matches) {
      if (m.point2D_idx1 >= n1 || m.point2D_idx2 >= n2) {
        throw Error("a match of images '" + rec.images[static_cast<std::size_t>(pair.image1)].name +
                    "' and '" + rec.images[static_cast<std::size_t>(pair.image2)].name +
                    "' refers to a keypoint index beyond the image's keypoints");
      }
      const int a = offset[static_cast<std::size_t>(pair.image1)] + static_cast<int>(m.point2D_idx1);
      const int b = offset[static_cast<std::size_t>(pair.image2)] + static_cast<int>(m.point2D_idx2);
      edges.emplace_back(a, b);
      adjacency[static_cast<std::size_t>(a)].push_back(b);
      adjacency[static_cast<std::size_t>(b)].push_back(a);
    }
  }
  for (auto& list : adjacency) std::sort(list.begin(), list.end());
  // Support of a match: keypoints matched to both of its ends (triangles in the match graph).
  std::vector<int> support(edges.size(), 0);
  TrackStats stats;
  stats.num_matches = edges.size();
  for (std::size_t e = 0; e < edges.size(); ++e) {
    const auto& u = adjacency[static_cast<std::size_t>(edges[e].first)];
    const auto& v = adjacency[static_cast<std::size_t>(edges[e].second)];
    std::size_t i = 0, j = 0;
    while (i < u.size() && j < v.size()) {
      if (u[i] < v[j]) {
        ++i;
      } else if (v[j] < u[i]) {
        ++j;
      } else {
        ++support[e];
        ++i;
        ++j;
      }
    }
    if (support[e] == 0) ++stats.num_unsupported_matches;
  }
  std::vector<std::size_t> order(edges.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t x, std::size_t y) { return support[x] > support[y]; });
  // Union-find whose roots carry their component's (image, node) pairs, sorted by image.
  std::vector<int> parent(num_nodes);
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<std::vector<std::pair<int, int>>> members_of(num_nodes);
  std::vector<char> used(num_nodes, 0);
  const auto find = [&](int x) {
    while (parent[static_cast<std::size_t>(x)] != x) {
      parent[static_cast<std::size_t>(x)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
      x = parent[static_cast<std::size_t>(x)];
    }
    return x;
  };
  const auto pixel_of = [&](int node) -> const Eigen::Vector2d& {
    const int image = image_of[static_cast<std::size_t>(node)];
    return rec.images[static_cast<std::size_t>(image)]
        .keypoints[static_cast<std::size_t>(node - offset[static_cast<std::size_t>(image)])];
  };
  // Two components join when they share no image, or only keypoints at one pixel in the images
  // they share: one detection described at several orientations (match keeps up to four), whose
  // descriptors can match different keypoints of a third image. The merged component keeps one
  // of them per image; the other is left out of the track (`duplicate`).
  std::vector<char> duplicate(num_nodes, 0);
  for (std::size_t e : order) {
    for (int n : {edges[e].first, edges[e].second}) {
      if (!used[static_cast<std::size_t>(n)]) {
        used[static_cast<std::size_t>(n)] = 1;
        members_of[static_cast<std::size_t>(n)] = {{image_of[static_cast<std::size_t>(n)], n}};
      }
    }
    int a = find(edges[e].first), b = find(edges[e].second);
    if (a == b) continue;
    const auto& ma = members_of[static_cast<std::size_t>(a)];
    const auto& mb = members_of[static_cast<std::size_t>(b)];
    std::vector<std::pair<int, int>> merged;
    std::vector<int> dropped;
    merged.reserve(ma.size() + mb.size());
    bool conflict = false;
    for (std::size_t i = 0, j = 0; i < ma.size() || j < mb.size();) {
      if (j == mb.size() || (i < ma.size() && ma[i].first < mb[j].first)) {
        merged.push_back(ma[i++]);
      } else if (i == ma.size() || mb[j].first < ma[i].first) {
        merged.push_back(mb[j++]);
      } else {
        if ((pixel_of(ma[i].second) - pixel_of(mb[j].second)).norm() > kSameKeypointPx) {
          conflict = true;
          break;
        }
        merged.push_back(ma[i++]);
        dropped.push_back(mb[j++].second);
      }
    }
    if (conflict) {
      ++stats.num_conflicting_matches;  // both hold a keypoint of the same image
      continue;
    }
    for (int n : dropped) duplicate[static_cast<std::size_t>(n)] = 1;
    stats.num_same_pixel_keypoints_joined += dropped.size();
    if (a > b) std::swap(a, b);
    parent[static_cast<std::size_t>(b)] = a;
    members_of[static_cast<std::size_t>(a)] = std::move(merged);
    members_of[static_cast<std::size_t>(b)].clear();
  }
  rec.tracks.clear();
  for (SfmImage& image : rec.images) image.track_of_keypoint.assign(image.keypoints.size(), -1);
  std::vector<int> track_of_root(num_nodes, -1);
  for (std::size_t n = 0; n < num_nodes; ++n) {
    if (!used[n] || duplicate[n]) continue;
    const int root = find(static_cast<int>(n));
    int& t = track_of_root[static_cast<std::size_t>(root)];
    if (t < 0) {
      t = static_cast<int>(rec.tracks.size());
      rec.tracks.emplace_back();
    }
    const int image = image_of[n];
    const int keypoint = static_cast<int>(n) - offset[static_cast<std::size_t>(image)];
    rec.tracks[static_cast<std::size_t>(t)].elements.push_back({image, keypoint});
    rec.images[static_cast<std::size_t>(image)].track_of_keypoint[static_cast<std::size_t>(keypoint)] = t;
  }
  for (Track& track : rec.tracks) track.in_point.assign(track.elements.size(), 0);
  stats.num_tracks = rec.tracks.size();
  return stats;
}

double ReprojectionErrorPx(const Reconstruction& rec, const Track& track,
                           const TrackElement& element) {
  const SfmImage& image = rec.images[static_cast<std::size_t>(element.image)];
  const auto pixel = geometry::ProjectPoint(rec.CameraOf(image), image.cam_from_world,
                                            track.point_in_world);
  if (!pixel) return std::numeric_limits<double>::infinity();
  return (*pixel - image.keypoints[static_cast<std::size_t>(element.keypoint)]).norm();
}

io::ColmapModel ToColmapModel(const Reconstruction& rec) {
  io::ColmapModel model;
  for (const SfmImage& image : rec.images) {
    if (!image.registered) continue;
    model.cameras[image.camera_id] = rec.CameraOf(image);
    io::ColmapImage out;
    out.name = image.name;
    out.camera_id = image.camera_id;
    out.cam_from_world = image.cam_from_world;
    out.points2D.resize(image.keypoints.size());
    for (std::size_t k = 0; k < image.keypoints.size(); ++k) out.points2D[k].xy = image.keypoints[k];
    model.images[image.image_id] = std::move(out);
  }
  std::uint64_t next_id = 1;
  for (const Track& track : rec.tracks) {
    if (!track.triangulated) continue;
    io::ColmapPoint3D point;
    point.xyz = track.point_in_world;
    point.rgb = track.rgb;
    point.error = track.mean_error_px;
    for (std::size_t e = 0; e < track.elements.size(); ++e) {
      if (!track.in_point[e]) continue;
      const SfmImage& image = rec.images[static_cast<std::size_t>(track.elements[e].image)];
      point.track.push_back({image.image_id, static_cast<std::uint32_t>(track.elements[e].keypoint)});
      model.images[image.image_id].points2D[static_cast<std::size_t>(track.elements[e].keypoint)].point3D_id = next_id;
    }
    model.points3D[next_id++] = std::move(point);
  }
  return model;
}

}  // namespace tk::sfm
