// The truth traces at the pull-outs of a FaceScene with short traces (docs/synth.md "Traces"):
// where the pulled-out blocks expose joint planes, every line where a plane meets the exposed
// surface is a trace of its set. Internal to tk_synth; face_scene.cpp calls it once the mesh, its
// normals and the grooves' truth are in place.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "face_model.hpp"
#include "tk/synth/face_scene.hpp"

namespace tk::synth::detail {

// Appends the pull-out lines to scene.traces (and their length to trace_length_m), with the
// counts and distances of FaceScene's pullout_* fields. face_set, vertex_term: the face solid's
// labels (face_volume.hpp); faces [0, face_faces) of scene.mesh are the solid's, face_region
// their regions. The lines are the boundaries of the labelled facets, and the boundaries of the
// vertices on each plane where those run beyond the facets' lines; lines a cell apart are one
// crease (the longer stays), and pieces shorter than trace_min_m are left out.
void PulloutTraceTruth(FaceScene& scene, const FaceModel& model, const std::vector<int>& face_set,
                       const std::vector<std::int64_t>& vertex_term,
                       const std::vector<int>& face_region, std::size_t face_faces);

// A groove runs where its plane meets the fracture; where a block bounded by that plane fell out,
// the plane meets the fracture along the pull-out's rim, so the groove beside the rim is the same
// trace as the rim line. The grooves' points within `reach` of a pull-out line of their own plane
// are left out; each run that remains is a groove where it is at least `min_length` long.
void DropGroovesAlongTheirPullouts(FaceScene& scene, double reach, double min_length);

}  // namespace tk::synth::detail
