// Human-readable summary of a shot's camera at one frame (`pupiltrack lens`).
#pragma once

#include <optional>
#include <string>

#include "core/result.h"
#include "lensmodel/shot_lens.h"

namespace pt {

// The camera at `frame` (default: the first row of frames.csv): lens data,
// focus, f and lens centre in mm and pixels, K1-K3, P1-P2, S1-S2, d_n,
// entrance pupil, pupil shift at the image corner, horizontal / vertical /
// diagonal field of view, valid region, T_B_C (rotation, quaternion,
// translation) and T_FP_C translation. Error for a frame not in frames.csv.
Result<std::string> FormatLensReport(const ShotLens& shot, std::optional<long long> frame,
                                     const std::string& shot_dir = "");

}  // namespace pt
