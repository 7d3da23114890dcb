#include "solver/state.h"

namespace pt {

SE3d CameraPose(const SolverInput& input, const SolveState& state, int k) {
  return SE3d::FromData(state.T_W_B[k].data()) * input.frames[k].T_B_C;
}

}  // namespace pt
