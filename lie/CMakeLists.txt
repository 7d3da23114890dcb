# pt_lie: header-only SO3 / SE3 (Sophus-style, own code) and ceres::Manifold adapters.
add_library(pt_lie INTERFACE)
target_include_directories(pt_lie INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(pt_lie INTERFACE Eigen3::Eigen Ceres::ceres)
