// RViz markers of one LocalCorrector decision: the chosen direction, the corridor and the obstacle bounds.
#pragma once

#include "lidar_local_corrector/CorrectorState.h"
#include "lidar_local_corrector/obstacle_point.h"

#include <visualization_msgs/MarkerArray.h>

#include <vector>

namespace lidar_local_corrector
{

// The corridor ahead as ObstacleSteering selects it (base_link).
struct CorridorGeometry
{
  double lookahead = 4.0;    // 0 <= x <= lookahead (m)
  double half_width = 0.75;  // |y| <= half_width (m)
  double min_height = 0.15;  // |h| >= min_height counts as obstacle (m)
};

// Fills markers (namespaces "direction", "corridor", "obstacle", "action") in state.header.frame_id.
// The arrow points along the commanded turn; its colour encodes the action (green NONE, yellow AVOID,
// orange ESCAPE, red EMERGENCY_* and BLIND).
void fillCorrectorMarkers(const CorrectorState& state, const CorridorGeometry& corridor,
                          const std::vector<ObstaclePoint>& points, visualization_msgs::MarkerArray& markers);

}  // namespace lidar_local_corrector
