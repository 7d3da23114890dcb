# pt_core: result types, binary and CSV I/O, the shot manifest, the readers of
# camera.csv, points.csv and tracks.csv, fixed frames.
add_library(pt_core binary_io.cc csv.cc shot.cc camera_csv.cc points_csv.cc tracks_csv.cc)
target_include_directories(pt_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pt_core PUBLIC Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json)
