# pt_solver: the Ceres visual-inertial bundle adjustment (../shared/DESIGN.md).
pt_module_library(pt_solver PUBLIC pt_core pt_lie pt_imu pt_lensmodel Ceres::ceres PRIVATE nlohmann_json::nlohmann_json)
