// synth: synthetic scenes with exact ground truth (docs/synth.md).
#include "commands.hpp"
#include "tk/core/error.hpp"

int main(int argc, char** argv) {
  return tk::core::RunTool("synth", [&] {
    tk::core::ToolApp app("synth",
                          "Generates synthetic scenes with exact ground truth for every workflow.\n"
                          "Each scene is a subcommand; 'synth SCENE --help' lists its options.");
    tk::tools::synth::SceneRunner run;
    // Scene registrations (see commands.hpp) go here.
    tk::tools::synth::AddChessboardCommand(app, &run);
    tk::tools::synth::AddFaceCommand(app, &run);
    tk::tools::synth::AddTunnelCommand(app, &run);
    tk::tools::synth::AddRoadwayCommand(app, &run);
    app.cli().require_subcommand(1);
    if (!app.Parse(argc, argv)) return 0;
    if (!run) throw tk::UsageError("no scene chosen (see 'synth --help')");
    const int code = run();
    app.FinishReport();
    return code;
  });
}
