# Figures (PNG), the 3D web viewer and the HTML report. OpenCV stays inside the figure and summary
# sources; viewer.cpp and report_page.cpp need only nlohmann::json.
tk_library(report
  SOURCES
    src/figures.cpp
    src/top_view.cpp
    src/profile_figures.cpp
    src/html.cpp
    src/viewer.cpp
    src/viewer_script.cpp
    src/report_page.cpp
    src/report_summary_png.cpp
  PUBLIC_DEPS tk_io
  PRIVATE_DEPS opencv_core opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json)
