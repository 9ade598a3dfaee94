#include "tk/segmentation/model_file.hpp"

#include <cmath>
#include <fstream>

#include "tk/core/error.hpp"

namespace tk::segmentation {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

NetworkOptions NetworkFromJson(const json& j) {
  NetworkOptions o;
  o.points = j.at("points").get<int>();
  o.radii = j.at("radii_m").get<std::vector<double>>();
  o.neighbours = j.at("neighbours").get<std::vector<int>>();
  o.centres = j.at("centres").get<std::vector<int>>();
  o.width = j.at("width").get<double>();
  o.spatial_attention = j.at("spatial_attention").get<bool>();
  o.gase = j.at("gase").get<bool>();
  o.reduction = j.at("reduction").get<int>();
  o.classes = j.at("classes").get<int>();
  o.extra_inputs = j.value("extra_inputs", 0);  // absent in models of the paper's network
  return o;
}

GeometricOptions FitFromJson(const json& j) {
  GeometricOptions g;
  g.slab_m = j.at("slab_m").get<double>();
  g.angle_bins = j.at("angle_bins").get<int>();
  g.quantile = j.at("quantile").get<double>();
  g.harmonics = j.at("harmonics").get<int>();
  g.threshold_m = j.at("threshold_m").get<double>();
  g.iterations = j.at("iterations").get<int>();
  return g;
}

ClassTable ClassesFromJson(const json& a) {
  if (!a.is_array()) throw Error("'classes' is not an array");
  ClassTable t;
  for (const auto& c : a) {
    if (c.at("id").get<int>() != t.size()) throw Error("class ids must be 0..n-1 in order");
    t.names.push_back(c.at("name").get<std::string>());
    t.wall.push_back(c.at("wall").get<bool>());
  }
  return t;
}

BlockOptions BlocksFromJson(const json& j) {
  BlockOptions b;
  b.length_m = j.at("length_m").get<double>();
  b.stride_m = j.at("stride_m").get<double>();
  b.min_points = j.at("min_points").get<int>();
  return b;
}

// The weights file: a plain name in the model folder, so a model folder moves as a whole.
fs::path WeightsFile(const json& doc, const fs::path& dir) {
  const std::string name = doc.value("weights", std::string("weights.bin"));
  const fs::path file(name);
  if (name.empty() || file.has_parent_path() || file.is_absolute() || name == "." || name == "..") {
    throw Error("'weights' must name a file inside the model folder, not '" + name + "'");
  }
  return dir / file;
}

}  // namespace

json NetworkJson(const NetworkOptions& o) {
  return {{"points", o.points}, {"radii_m", o.radii}, {"neighbours", o.neighbours}, {"centres", o.Centres()},
          {"width", o.width}, {"spatial_attention", o.spatial_attention}, {"gase", o.gase},
          {"reduction", o.reduction}, {"classes", o.classes}, {"extra_inputs", o.extra_inputs},
          {"model", "pointnet2-tunnel"}};
}

json InputsJson(const std::optional<GeometricOptions>& wall_residual) {
  json j;
  j["channels"] = wall_residual ? json{"s", "h", "v", "wall_residual_dm"} : json{"s", "h", "v"};
  if (wall_residual) {
    const GeometricOptions& g = *wall_residual;
    j["wall_residual_fit"] = {{"slab_m", g.slab_m},         {"angle_bins", g.angle_bins}, {"quantile", g.quantile},
                              {"harmonics", g.harmonics}, {"threshold_m", g.threshold_m}, {"iterations", g.iterations}};
  }
  return j;
}

json ClassesJson(const ClassTable& t) {
  json a = json::array();
  for (int i = 0; i < t.size(); ++i) {
    a.push_back({{"id", i}, {"name", t.names[static_cast<std::size_t>(i)]}, {"wall", bool(t.wall[static_cast<std::size_t>(i)])}});
  }
  return a;
}

json BlocksJson(const BlockOptions& b) {
  return {{"length_m", b.length_m}, {"stride_m", b.stride_m}, {"min_points", b.min_points}};
}

SegmentModel ReadSegmentModel(const fs::path& dir) {
  const fs::path path = dir / "model.json";
  std::ifstream in(path);
  if (!in) throw Error(path.string() + ": cannot read the model (give the folder segment train wrote)");
  SegmentModel m;
  try {
    json doc;
    in >> doc;
    if (!doc.is_object()) throw Error("not a " + std::string(kSegmentModelFormat) + " file");
    if (doc.value("format", "") != kSegmentModelFormat) throw Error("not a " + std::string(kSegmentModelFormat) + " file");
    const int version = doc.value("format_version", 0);
    if (version != kSegmentModelFormatVersion) {
      throw Error("format_version " + std::to_string(version) + ", this build reads " +
                  std::to_string(kSegmentModelFormatVersion));
    }
    const json& arch = doc.at("architecture");
    if (arch.value("model", "") != "pointnet2-tunnel") {
      throw Error("architecture '" + arch.value("model", std::string("?")) + "' is not pointnet2-tunnel");
    }
    m.network = NetworkFromJson(arch);
    m.classes = ClassesFromJson(doc.at("classes"));
    m.blocks = BlocksFromJson(doc.at("blocks"));
    m.label_field = doc.at("label_field").get<std::string>();
    m.radius_m = doc.at("training").at("radius_estimate_m").get<double>();
    m.weights = WeightsFile(doc, dir);
    if (doc.contains("inputs") && doc.at("inputs").contains("wall_residual_fit")) {
      m.wall_residual = FitFromJson(doc.at("inputs").at("wall_residual_fit"));
    }
  } catch (const json::exception& e) {
    throw Error(path.string() + ": bad model file: " + e.what());
  } catch (const Error& e) {
    throw Error(path.string() + ": " + e.what());
  }
  std::string why;
  if (!m.network.Check(&why) || !m.classes.Check(&why) || !m.blocks.Check(&why)) throw Error(path.string() + ": " + why);
  if (m.network.classes != m.classes.size()) throw Error(path.string() + ": architecture classes != class table size");
  if (m.network.extra_inputs != (m.wall_residual ? 1 : 0)) {
    throw Error(path.string() + ": architecture extra_inputs " + std::to_string(m.network.extra_inputs) +
                " does not match the inputs entry (" + (m.wall_residual ? "1 with wall_residual_fit" : "0 without it") + ")");
  }
  if (m.wall_residual && !m.wall_residual->Check(&why)) throw Error(path.string() + ": inputs.wall_residual_fit: " + why);
  if (!(m.radius_m > 0) || !std::isfinite(m.radius_m)) {
    throw Error(path.string() + ": training.radius_estimate_m must be a positive number");
  }
  return m;
}

}  // namespace tk::segmentation
