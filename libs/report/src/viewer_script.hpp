// The JavaScript and the page shell of the 3D view (viewer.hpp), kept apart from the C++ that
// fills them in.
#pragma once

namespace tk::report::detail {

// A JavaScript function expression `function (id, data) {...}` that draws the scene JSON `data`
// into the element `id` (written for three.js r111: BufferGeometry.setAttribute,
// THREE.VertexColors, examples/js OrbitControls).
const char* ViewerScript();

// The standalone page; @TITLE@, @BG@ and @SCRIPT@ are replaced by the writer.
const char* ViewerPageShell();

}  // namespace tk::report::detail
