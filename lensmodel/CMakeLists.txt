# pt_lensmodel: per-frame Cooke camera (distortion, non-central ray, T_B_C) and shading. Eigen only.
pt_module_library(pt_lensmodel PUBLIC pt_core pt_lie)
