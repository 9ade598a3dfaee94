// The 3D view for the browser, one for the whole toolkit: the report page embeds it and `twin view`
// writes it as a page of its own. three.js (Debian's libjs-three, r111) draws triangle meshes -
// with per-face colour layers (a menu picks one), per-vertex colours or a PNG texture - and
// polylines; OrbitControls orbit (left drag), pan (right drag) and zoom (wheel); one button per
// preset view. The geometry travels inside the page as base64 little-endian typed arrays (Float32
// positions relative to the scene centre, so survey coordinates keep their precision; Uint32
// triangle indices; Uint8 RGB), textures as PNG data URIs (a page opened from disk may not read
// texture files into WebGL, a data URI it may): no loader, no network.
//
// When the first frame is drawn with every texture loaded the page sets
// `document.body.dataset.tkViewer` to "ready", or to "error: ..." (no WebGL, three.js missing, a
// texture that does not decode); the standalone page also shows that in its status line. Tests
// and users read it.
//
// Failure: FindThreeJs and the writers throw tk::Error naming the folder searched when
// libjs-three is not installed, a mesh is malformed (index out of range, counts that differ) or a
// file cannot be written.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "tk/io/gltf.hpp"

namespace tk::report {

using Rgb8 = std::array<std::uint8_t, 3>;

struct ViewerColourLayer {
  std::string name;                                 // shown in the layer menu ("flatness class")
  std::vector<Rgb8> colours;                        // one per face
  std::vector<std::pair<std::string, Rgb8>> legend;
};

struct ViewerMesh {
  std::string name;
  std::vector<Eigen::Vector3d> vertices;  // any frame; the viewer centres the scene
  std::vector<Eigen::Vector3i> faces;     // vertex indices
  // Colour, first that applies: `layers` (per face, a menu picks one); else `colour` times the
  // per-vertex `vertex_colours` (sRGB) and / or the texture at `uvs` (v = 0 at the top).
  std::vector<ViewerColourLayer> layers;
  std::vector<Rgb8> vertex_colours;       // empty or one per vertex
  std::vector<Eigen::Vector2f> uvs;       // empty or one per vertex
  int texture = -1;                       // index into ViewerScene::textures_png, or -1
  Rgb8 colour = {185, 185, 180};
};

struct ViewerPolylines {
  std::string name;  // "traces"
  Rgb8 colour = {20, 20, 20};
  std::vector<std::vector<Eigen::Vector3d>> lines;
};

struct ViewerPreset {
  std::string name;                                 // button label
  Eigen::Vector3d eye = Eigen::Vector3d(0, 0, 10);  // camera position, in the meshes' frame
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  Eigen::Vector3d up = Eigen::Vector3d::UnitY();
};

struct ViewerScene {
  std::vector<ViewerMesh> meshes;
  std::vector<ViewerPolylines> polylines;
  std::vector<std::string> textures_png;  // PNG file bytes
  // Empty: one view from the side the surfaces face (area-weighted mean normal), about `up`.
  std::vector<ViewerPreset> presets;
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  bool lit = true;                // Lambert shading; false: colours and textures as they are
  Rgb8 background = {238, 242, 246};
  double fov_deg = 40.0;
};

// Where the view goes: a block of `height_px` in a page, or (height_px = 0) the whole window.
struct ViewerFrame {
  std::string element_id = "tk-viewer";  // the <div> id (unique within the page)
  int height_px = 560;
};

// The folder holding three.min.js and examples/js/controls/OrbitControls.js: $TK_THREE_JS_DIR if
// set, else /usr/share/javascript/three.
std::filesystem::path FindThreeJs();
// <script> with three.min.js and OrbitControls inlined, for a page that embeds ViewerHtml.
std::string ThreeJsScriptTag();

// The bar (layer menu, legend, polyline key, preset buttons) and the <div> and <script> that draw
// `scene`; needs ThreeJsScriptTag earlier in the page.
std::string ViewerHtml(const ViewerScene& scene, const ViewerFrame& frame = {});

// A folder any browser opens from disk: index.html (the view filling the window, with a status
// line), three.min.js and OrbitControls.js copied from libjs-three, model.js (`window.TK_MODEL =`
// the scene as JSON: fov, bounds, presets and the arrays, relative to the scene centre). Written
// atomically, replacing the folder. `title` names the page.
void WriteViewerFolder(const std::filesystem::path& output_dir, const std::string& title,
                       const ViewerScene& scene);

// A glTF scene as a viewer scene: unlit, per-vertex colours converted from linear to sRGB, the
// base colour, textures and uvs kept, a dark background (#181c22), Y up. tk::Error for a
// malformed mesh (index out of range, uvs or colours differing in count, no such texture).
ViewerScene ViewerSceneFromGltf(const io::GltfScene& gltf);

}  // namespace tk::report
