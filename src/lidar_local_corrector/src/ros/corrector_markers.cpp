#include "lidar_local_corrector/ros/corrector_markers.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace lidar_local_corrector
{
namespace
{

std_msgs::ColorRGBA actionColour(uint8_t action)
{
  std_msgs::ColorRGBA c;
  c.a = 1.0f;
  switch (action)
  {
    case CorrectorState::NONE:
      c.g = 1.0f;
      break;
    case CorrectorState::AVOID:
      c.r = 1.0f;
      c.g = 1.0f;
      break;
    case CorrectorState::ESCAPE:
      c.r = 1.0f;
      c.g = 0.5f;
      break;
    default:
      c.r = 1.0f;
      break;
  }
  return c;
}

visualization_msgs::Marker baseMarker(const CorrectorState& state, const char* ns, int type)
{
  visualization_msgs::Marker m;
  m.header = state.header;
  m.ns = ns;
  m.id = 0;
  m.type = type;
  m.action = visualization_msgs::Marker::ADD;
  m.pose.orientation.w = 1.0;
  m.lifetime = ros::Duration(1.0);
  return m;
}

geometry_msgs::Point point(double x, double y, double z)
{
  geometry_msgs::Point p;
  p.x = x;
  p.y = y;
  p.z = z;
  return p;
}

// Heading of the arrow: the turn angle on the chosen side (straight ahead without a turn).
visualization_msgs::Marker directionArrow(const CorrectorState& state)
{
  auto m = baseMarker(state, "direction", visualization_msgs::Marker::ARROW);
  const double yaw = state.side * state.turn_angle;
  const double length = state.action == CorrectorState::BLIND ? 0.3 : 2.0;
  m.points.push_back(point(0.0, 0.0, 0.2));
  m.points.push_back(point(length * std::cos(yaw), length * std::sin(yaw), 0.2));
  m.scale.x = 0.08;  // shaft diameter (m)
  m.scale.y = 0.16;  // head diameter (m)
  m.scale.z = 0.25;  // head length (m)
  m.color = actionColour(state.action);
  return m;
}

visualization_msgs::Marker rectangle(const CorrectorState& state, const char* ns, double x0, double x1, double y0,
                                     double y1, const std_msgs::ColorRGBA& colour)
{
  auto m = baseMarker(state, ns, visualization_msgs::Marker::LINE_STRIP);
  m.points = { point(x0, y0, 0.05), point(x1, y0, 0.05), point(x1, y1, 0.05), point(x0, y1, 0.05),
               point(x0, y0, 0.05) };
  m.scale.x = 0.03;  // line width (m)
  m.color = colour;
  return m;
}

// Bounding box of the obstacle points in the corridor: x from D to the farthest point, y from y_min to y_max.
bool obstacleBounds(const CorridorGeometry& c, const std::vector<ObstaclePoint>& points, double bounds[4])
{
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const auto& p : points)
  {
    const bool in_corridor = p.x >= 0.0 && p.x <= c.lookahead && std::abs(p.y) <= c.half_width;
    if (!in_corridor || std::abs(p.h) < c.min_height)
      continue;
    x0 = std::min<double>(x0, p.x);
    x1 = std::max<double>(x1, p.x);
    y0 = std::min<double>(y0, p.y);
    y1 = std::max<double>(y1, p.y);
  }
  bounds[0] = x0, bounds[1] = x1, bounds[2] = y0, bounds[3] = y1;
  return x0 <= x1;
}

}  // namespace

void fillCorrectorMarkers(const CorrectorState& state, const CorridorGeometry& corridor,
                          const std::vector<ObstaclePoint>& points, visualization_msgs::MarkerArray& markers)
{
  markers.markers.push_back(directionArrow(state));
  std_msgs::ColorRGBA grey;
  grey.r = grey.g = grey.b = 0.7f;
  grey.a = 0.6f;
  markers.markers.push_back(
      rectangle(state, "corridor", 0.0, corridor.lookahead, -corridor.half_width, corridor.half_width, grey));
  double b[4];
  if (state.obstacle && state.action != CorrectorState::BLIND && obstacleBounds(corridor, points, b))
  {
    std_msgs::ColorRGBA red;
    red.r = 1.0f;
    red.a = 1.0f;
    markers.markers.push_back(rectangle(state, "obstacle", b[0], b[1], b[2], b[3], red));
  }
  else
  {
    auto clear = baseMarker(state, "obstacle", visualization_msgs::Marker::LINE_STRIP);
    clear.action = visualization_msgs::Marker::DELETE;
    markers.markers.push_back(clear);
  }
  auto text = baseMarker(state, "action", visualization_msgs::Marker::TEXT_VIEW_FACING);
  text.pose.position = point(0.0, 0.0, 1.0);
  text.scale.z = 0.25;  // text height (m)
  text.color = actionColour(state.action);
  text.text = state.reason;
  markers.markers.push_back(text);
}

}  // namespace lidar_local_corrector
