// A deterministic Ceres parameter ordering (issue 12; docs/solver.md
// "Determinism").
//
// Ceres 2.1 keeps the blocks of one ordering group in a std::set<double*>,
// i.e. by address, and when no ordering is given puts every block in one
// group. The program's column order, the Schur eliminator's order and the
// ties of the fill-reducing ordering then follow where the heap placed the
// state's vectors, which changes from one solve to the next within a process:
// the same shot solved twice in one process gave two different results (the
// nodal pan's b_a[2] 0.0139804 vs 0.0139612 m/s^2).
//
// DeterministicOrdering: the e_blocks (the Schur complement's eliminated
// blocks) in group 0, which is ordered by address, so they must come from one
// contiguous array in index order (a std::vector's elements); every other
// block in a group of its own, in the order given. Only blocks the problem
// has are added; every block of the problem must be listed (checked: a block
// left out would make Ceres reject the ordering or bring the addresses back).
#pragma once

#include <memory>
#include <stdexcept>
#include <vector>

#include "ceres/ceres.h"

namespace pt {

inline std::shared_ptr<ceres::ParameterBlockOrdering> DeterministicOrdering(
    const ceres::Problem& problem, const std::vector<double*>& e_blocks,
    const std::vector<double*>& f_blocks) {
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (double* b : e_blocks) {
    if (problem.HasParameterBlock(b) && !ordering->IsMember(b)) ordering->AddElementToGroup(b, 0);
  }
  int group = 1;
  for (double* b : f_blocks) {
    if (problem.HasParameterBlock(b) && !ordering->IsMember(b)) {
      ordering->AddElementToGroup(b, group++);
    }
  }
  if (ordering->NumElements() != problem.NumParameterBlocks()) {
    throw std::logic_error("DeterministicOrdering: " + std::to_string(ordering->NumElements()) +
                           " of the problem's " + std::to_string(problem.NumParameterBlocks()) +
                           " parameter blocks listed");
  }
  return ordering;
}

}  // namespace pt
