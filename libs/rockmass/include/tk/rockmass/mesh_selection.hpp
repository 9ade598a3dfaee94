// Selecting part of a mesh by a per-face field, e.g. only the face (region 0) of a `synth face`
// mesh, or one set of a `structplanes` output. The result keeps only the vertices its faces use
// (in their original order), every vertex and face field, and the origin.
#pragma once

#include <string>

#include "tk/io/point_cloud.hpp"

namespace tk::rockmass {

// Parses "FIELD=VALUE" (VALUE a number). Throws tk::UsageError when malformed.
std::pair<std::string, double> ParseFaceSelection(const std::string& text);

// Faces whose field `name` equals `value`. Throws tk::Error naming `source` when the mesh has no
// such per-face field, or no face matches.
io::TriangleMesh SelectFaces(const io::TriangleMesh& mesh, const std::string& name, double value,
                             const std::string& source);

}  // namespace tk::rockmass
