// convert: point clouds between PLY, LAS, PCD and XYZ/CSV; --info prints a JSON summary.
// docs/convert.md
#include <iostream>
#include <nlohmann/json.hpp>

#include "tk/core/cli.hpp"
#include "tk/core/error.hpp"
#include "tk/core/log.hpp"
#include "tk/io/convert.hpp"

int main(int argc, char** argv) {
  return tk::core::RunTool("convert", [&] {
    tk::core::ToolApp app(
        "convert",
        "Converts point clouds between PLY, LAS, PCD and XYZ/CSV (by extension),\n"
        "keeping every field the output format can hold; --info prints a JSON\n"
        "summary of INPUT to stdout.");
    tk::io::ConvertOptions options;
    bool info = false;
    std::string columns, delimiter;
    auto& cli = app.cli();
    cli.add_option("input", options.input, "Input cloud (.ply .las .pcd .xyz .txt .csv)")
        ->required();
    cli.add_option("-o,--output", options.output, "Output cloud; its extension picks the format");
    cli.add_flag("--info", info, "Print a JSON summary of INPUT (no output file)");
    cli.add_option("--format", options.format,
                   "Output format when not from the extension: ply las pcd xyz csv");
    cli.add_flag("--ascii", options.ascii, "PLY/PCD: write text instead of binary");
    cli.add_option("--columns", columns,
                   "XYZ/CSV input columns, comma-separated, e.g. x,y,z,intensity,label "
                   "(default: the header line, else x,y,z,field_3,...)");
    cli.add_option("--delimiter", delimiter,
                   "XYZ/CSV delimiter: ',' ';' 'tab' or 'space' (default: detected on input, "
                   "',' for .csv and space otherwise on output)");
    cli.add_option("--scale", options.las_scale_m, "LAS coordinate resolution in metres")
        ->capture_default_str();
    cli.add_option("--point-format", options.las_point_format,
                   "LAS point data format 0-3 or 6-8 (default -1: chosen from the fields)")
        ->capture_default_str();
    bool no_extra_bytes = false;
    cli.add_flag("--no-extra-bytes", no_extra_bytes,
                 "LAS: drop fields without a LAS slot and normals instead of writing Extra Bytes");
    if (!app.Parse(argc, argv)) return 0;
    options.las_extra_bytes = !no_extra_bytes;
    if (!columns.empty()) {
      std::string name;
      for (char c : columns + ",") {
        if (c == ',') {
          options.columns.push_back(name);
          name.clear();
        } else {
          name += c;
        }
      }
    }
    if (delimiter == "tab" || delimiter == "\\t") {
      options.delimiter = '\t';
    } else if (delimiter == "space") {
      options.delimiter = ' ';
    } else if (delimiter.size() == 1) {
      options.delimiter = delimiter[0];
    } else if (!delimiter.empty()) {
      throw tk::UsageError("--delimiter must be one of , ; tab space");
    }
    app.report().AddInput(options.input);
    if (info) {
      if (!options.output.empty()) throw tk::UsageError("--info writes no output; drop -o");
      tk::io::PointCloudReadOptions read;
      read.xyz.columns = options.columns;
      read.xyz.delimiter = options.delimiter;
      const auto format = tk::io::CloudFormatFromPath(options.input);
      const auto cloud = tk::io::ReadPointCloud(options.input, read);
      const std::string json = tk::io::CloudInfoJson(cloud, format, options.input);
      std::cout << json;
      app.report().results() = nlohmann::json::parse(json);
      app.FinishReport();
      return 0;
    }
    if (options.output.empty()) throw tk::UsageError("no output file: give -o OUTPUT (or --info)");
    const auto result = tk::io::RunConvert(options, app.progress());
    for (const auto& w : result.warnings) {
      tk::core::LogWarning(w);
      app.report().AddWarning(w);
    }
    app.report().AddOutput(options.output);
    app.report().results() = {{"points", result.points},
                              {"input_format", tk::io::CloudFormatName(result.input_format)},
                              {"output_format", tk::io::CloudFormatName(result.output_format)}};
    app.FinishReport();
    return 0;
  });
}
