// Each scene of `synth` is a subcommand defined in its own file. An Add*Command function adds the
// subcommand and its options to the app and, when the subcommand is chosen, stores in *run what
// main() calls after parsing.
#pragma once

#include <functional>

#include "tk/core/cli.hpp"

namespace tk::tools::synth {

using SceneRunner = std::function<int()>;

// One line per scene, in the order `synth --help` lists them.
void AddChessboardCommand(tk::core::ToolApp& app, SceneRunner* run);
void AddFaceCommand(tk::core::ToolApp& app, SceneRunner* run);
void AddTunnelCommand(tk::core::ToolApp& app, SceneRunner* run);
void AddRoadwayCommand(tk::core::ToolApp& app, SceneRunner* run);
// void AddRoadwayCommand(tk::core::ToolApp& app, SceneRunner* run);

}  // namespace tk::tools::synth
