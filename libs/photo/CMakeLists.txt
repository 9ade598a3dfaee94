# Photogrammetry front end: calibration, preprocessing, SIFT matching and verification
# ([face-blasting] §2.2-2.4). OpenCV stays inside src/.
tk_library(photo
  SOURCES
    src/calibrate.cpp
    src/enhance.cpp
    src/image_list.cpp
    src/descriptor_dots.cpp
    src/match.cpp
    src/marker_detect.cpp
    src/match_truth.cpp
  PUBLIC_DEPS tk_core tk_io tk_geometry
  PRIVATE_DEPS tk_report nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs
               opencv_calib3d opencv_features2d opencv_flann opencv_aruco)
