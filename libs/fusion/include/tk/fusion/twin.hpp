// `twin`: the textured box model of the roadway ([roadway-twin] §2.6, Figure 14/20). The box has
// the measured d, w, h (orthoview.json): five quads (roof, floor, ribs, face; the near end open)
// whose four vertices carry UV (0,0) (1,0) (1,1) (0,1) at the view's image corners, so each
// orthographic view is its texture; the feature-object surfaces of `regiongrow` (features.ply)
// are added with their vertex colours. Model frame (glTF's +Y up): x = X - x_mid (right),
// y = Z - z_floor (up), z = y_face - Y (from the face towards the viewer), metres.
//
// Outputs: twin.obj + twin.mtl + the five PNG textures (OBJ's v is flipped: v_obj = 1 - v),
// twin.glb (glTF 2.0 binary, textures embedded; tk/io/gltf.hpp), twin.json.
// `twin view` turns twin.glb into a self-contained HTML viewer (tk/report/viewer.hpp) with
// the paper's preset views: bottom, left, right and front.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "tk/core/progress.hpp"
#include "tk/io/gltf.hpp"

namespace tk::fusion {

struct TwinInputs {
  std::filesystem::path orthoview_dir;  // orthoview's output folder
  std::filesystem::path features;       // optional: regiongrow's features.ply
};

// The model as glTF meshes (box quads first, then one mesh per feature object).
io::GltfScene BuildTwin(const TwinInputs& in, nlohmann::json* summary);

nlohmann::json RunTwin(const TwinInputs& in, const std::filesystem::path& output_dir, core::Progress& progress);

struct TwinViewOptions {
  std::string title = "Roadway digital twin";
  int width_px = 1280;  // the canvas fills the window; these size the preset framing only
};
// Writes the HTML viewer of a twin.glb into `output_dir` (index.html + scripts).
nlohmann::json RunTwinView(const std::filesystem::path& glb, const TwinViewOptions& options,
                           const std::filesystem::path& output_dir);

}  // namespace tk::fusion
