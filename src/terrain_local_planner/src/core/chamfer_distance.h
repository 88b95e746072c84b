// The two-pass chamfer distance transform the local planner measures its corridor, its previous plan's side
// and the approach's standoff from hazards with. Internal to the core.
#pragma once

#include <vector>

namespace terrain_local_planner
{
/// In place on an n x n row-major grid: each cell's distance, in cells, to the nearest cell that holds 0,
/// along 8-connected steps of 1 and sqrt 2 (Borgefors 1986; within 8 % of the Euclidean distance). Cells
/// start at 0 (sources) or +inf; with no source they all stay +inf. Throws std::invalid_argument when d
/// does not hold n * n cells.
void chamferDistance(std::vector<float>& d, int n);
}  // namespace terrain_local_planner
