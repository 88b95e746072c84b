"""nav_geometry: planar geometry shared by the navigation packages (ROS-free, numpy only).

Modules:
  angles    angle wrapping; yaw and tilt of a quaternion
  polyline  polylines: arc lengths, projection of points (cross-track error, progress, distance)
"""
