// The `report` tool: one self-contained HTML page (and a PNG summary) for a face, a tunnel or a
// roadway, built from a folder of step outputs: the JSON run reports the tools write with
// --report (recognised by their "tool" and "schema_version" keys), the PNG figures they list as
// outputs, and the meshes and polylines the 3D view draws.
//
// Honesty rules: a section whose steps have no report in the folder says "not run" and names the
// steps; a number a report does not carry is shown as "not reported"; nothing is filled with
// zeros. Figures are embedded as data URIs and three.js is inlined, so the page works offline.
//
// Failure: tk::Error when the folder does not exist, holds no run report at all, a report is not
// valid JSON (file named), or a mesh / polyline file named in the options cannot be read.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "tk/core/progress.hpp"
#include "tk/report/viewer.hpp"

namespace tk::report {

struct ReportPageOptions {
  std::string kind = "auto";  // face | tunnel | roadway | auto (from the reports found)
  std::string title;          // default: "<Kind> report: <folder name>"
  std::string mesh;           // PLY or OBJ for the 3D view; default: the curvature / structplanes
                              // output mesh (face), the twin's OBJ (roadway)
  std::string traces;         // polylines (OBJ `l` lines) drawn on it; default: the traces output
  bool view_3d = true;
  std::size_t max_view_faces = 400000;  // larger meshes are thinned for the page (every k-th face)
  std::size_t max_figures_per_section = 8;
  std::size_t max_photos = 3;           // photos from an images/ folder, as 480 px thumbnails
  bool Check(std::string* why) const;
};

struct Highlight {
  std::string label;
  std::string value;  // formatted with its unit, or "not reported"
};

struct Section {
  std::string id;                  // "flatness"
  std::string title;               // "Flatness classes"
  std::vector<std::string> tools;  // the steps that feed it ("curvature")
  bool run = false;                // false: none of `tools` has a report in the folder
  std::vector<Highlight> highlights;
  std::vector<std::filesystem::path> figures;  // PNGs, in display order
  std::string html;                // the section's tables, already escaped
};

struct StepStatus {
  std::string tool;
  bool run = false;
  std::filesystem::path report;  // its run report, empty when not run
  std::string summary;           // version and wall time, or "not run"
};

struct ReportPage {
  std::string kind, title;
  std::filesystem::path folder;
  std::vector<StepStatus> steps;
  std::vector<Section> sections;
  std::vector<std::filesystem::path> inputs;  // every file the page was built from
  std::vector<std::filesystem::path> photos;
  bool has_view = false;
  ViewerScene viewer;
  std::string view_source;  // what the 3D view draws, in words
  std::size_t view_faces = 0, view_polylines = 0;
  std::vector<std::string> warnings;
};

// Reads the folder and assembles the page (nothing written).
ReportPage BuildReportPage(const std::filesystem::path& folder, const ReportPageOptions& options,
                           core::Progress& progress);

// The page as one HTML document (figures and photos as data URIs, three.js inlined).
std::string ReportPageHtml(const ReportPage& page);

// A single PNG with the highlights of every section and the main figures, for where a page
// cannot go (mail, print). Atomic; throws tk::Error when it cannot be written.
void WriteReportSummaryPng(const std::filesystem::path& path, const ReportPage& page);

// data:image/...;base64 URI of an image file; images wider or taller than `max_px` (0: never)
// are scaled down and re-encoded as JPEG. Throws tk::Error when the file cannot be read.
std::string ImageDataUri(const std::filesystem::path& path, int max_px);

}  // namespace tk::report
