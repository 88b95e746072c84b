"""path_adjuster: ROS-free core of the path-following controller, the command mux and the watchdog.

Modules:
  control   the cross-track P-controller of the paper (eq. 13-14) with a look-ahead heading term
  mux       the command mux (adjuster / corrector override) and the freshness watchdog
The path geometry (projection, cross-track error, look-ahead point) is nav_geometry.polyline.
"""
