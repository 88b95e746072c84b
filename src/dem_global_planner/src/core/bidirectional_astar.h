// Parallel bidirectional A* (AStarParams::threads = 2, or 0 on large grids): exactly optimal, one thread
// from the start and one from the goal. The speed-up beside the paper's A* (astar.cpp); the algorithm
// and its proof are in bidirectional_astar.cpp. Internal to the core.
#pragma once

#include <functional>
#include <vector>

#include "bucket_queue.h"
#include "dem_global_planner/astar.h"
#include "padded_grid.h"

namespace dem_global_planner::detail
{
class BidirectionalAStar
{
public:
  /// Plans on `grid` with the step cost of AStarParams (resolution_m, cost_weight). The forward side uses
  /// the caller's records and queue (`forward_nodes`, `forward_open`), the backward side this object's,
  /// both kept between calls. `load_forward` runs on this thread while the second one fills the backward
  /// records: it must fill `forward_nodes` (copyGrid), validate the grid (throw std::invalid_argument),
  /// set result.start and result.goal and return the largest cost of the grid. Fills `result` as
  /// AStar::plan does; the reason of an unreachable goal names the bidirectional search.
  void plan(const CostGrid& grid, double resolution_m, double cost_weight, std::vector<Node>& forward_nodes,
            BucketQueue& forward_open, const std::function<float()>& load_forward, AStarResult& result);

private:
  struct Meeting;  // what the two sides share: mu, their last popped keys, the stop flag
  struct Side;     // one direction: its records, queue, source, target and potential
  static void searchSide(Side& me, Meeting& meeting);

  std::vector<Node> nodes_back_;  // backward records (padded grid), kept between calls
  BucketQueue open_back_;         // backward queue, kept between calls
};

}  // namespace dem_global_planner::detail
