// pybind11 module terrain_local_planner.core: the `fused` method's C++ cores (TerrainMap, Traversability,
// LocalPlanner) for benchmarks, offline tools and tests. Parameters are keyword arguments named as the
// fields of the C++ params structs; an unknown name raises TypeError listing the accepted ones. Grids come
// back as numpy arrays in the map window's order: [row = y, col = x] from the window origin.
#include "terrain_local_planner/local_planner.h"
#include "terrain_local_planner/scan_registration.h"
#include "terrain_local_planner/terrain_map.h"
#include "terrain_local_planner/traversability.h"

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>

namespace py = pybind11;
using namespace terrain_local_planner;

namespace
{
template <typename Params>
using FieldTable = std::map<std::string, std::function<void(Params&, py::handle)>>;

#define FIELD(name)                                                           \
  {                                                                           \
#name, [](auto& p, py::handle v) { p.name = v.cast<decltype(p.name)>(); } \
  }

const FieldTable<TerrainMapParams>& mapFields()
{
  static const FieldTable<TerrainMapParams> t = { FIELD(resolution_m),
                                                  FIELD(size_cells),
                                                  FIELD(keep_radius_m),
                                                  FIELD(max_age_s),
                                                  FIELD(max_ground_weight),
                                                  FIELD(ray_margin_m),
                                                  FIELD(stale_ground_margin_m),
                                                  FIELD(ray_end_skip_m),
                                                  FIELD(ray_walk_height_m),
                                                  FIELD(max_ray_length_m),
                                                  FIELD(max_point_above_sensor_m),
                                                  FIELD(ray_decimation),
                                                  FIELD(ray_azimuth_bins),
                                                  FIELD(num_threads),
                                                  FIELD(clear_after_scans),
                                                  FIELD(clear_margin_m),
                                                  FIELD(clear_stand_m),
                                                  FIELD(box_epoch_s) };
  return t;
}

const FieldTable<TraversabilityParams>& travFields()
{
  static const FieldTable<TraversabilityParams> t = { FIELD(max_step_m),
                                                      FIELD(max_tip_deg),
                                                      FIELD(footprint_radius_m),
                                                      FIELD(unknown_margin_m),
                                                      FIELD(plane_window_radius_m),
                                                      FIELD(step_window_radius_m),
                                                      FIELD(negative_window_radius_m),
                                                      FIELD(depression_window_radius_m),
                                                      FIELD(depression_ground_share),
                                                      FIELD(min_plane_cells),
                                                      FIELD(hole_island_max_m2),
                                                      FIELD(hole_island_min_cells),
                                                      FIELD(hole_island_range_m),
                                                      FIELD(hole_island_drop_m),
                                                      FIELD(slope_weight),
                                                      FIELD(step_weight),
                                                      FIELD(roughness_weight),
                                                      FIELD(roughness_scale_m),
                                                      FIELD(unknown_cost),
                                                      FIELD(supported_cost),
                                                      FIELD(prior_weight),
                                                      FIELD(num_threads) };
  return t;
}

const FieldTable<LocalPlannerParams>& plannerFields()
{
  static const FieldTable<LocalPlannerParams> t = { FIELD(inflation_radius_m),
                                                    FIELD(narrow_inflation_radius_m),
                                                    FIELD(narrow_speed_mps),
                                                    FIELD(narrow_measure_distance_m),
                                                    FIELD(narrow_closure_radius_m),
                                                    FIELD(narrow_centre_shift_m),
                                                    FIELD(clearance_radius_m),
                                                    FIELD(clearance_cost),
                                                    FIELD(footprint_front_m),
                                                    FIELD(cost_weight),
                                                    FIELD(start_snap_radius_m),
                                                    FIELD(edge_margin_m),
                                                    FIELD(exit_band_m),
                                                    FIELD(exit_spread_m),
                                                    FIELD(corridor_half_width_m),
                                                    FIELD(keep_side_cost),
                                                    FIELD(keep_side_width_m),
                                                    FIELD(resume_free_distance_m),
                                                    FIELD(off_path_exit_penalty),
                                                    FIELD(max_speed_mps),
                                                    FIELD(decel_mps2),
                                                    FIELD(stop_margin_m),
                                                    FIELD(slope_speed_factor),
                                                    FIELD(slope_lookahead_m),
                                                    FIELD(max_tip_deg),
                                                    FIELD(hazard_slow_radius_m),
                                                    FIELD(hazard_slow_speed_mps),
                                                    FIELD(hazard_slow_lookahead_m),
                                                    FIELD(stop_before_backout_s),
                                                    FIELD(backout_distance_m),
                                                    FIELD(backout_speed_mps),
                                                    FIELD(backout_tolerance_m),
                                                    FIELD(blocked_after_s),
                                                    FIELD(track_spacing_m),
                                                    FIELD(track_length_m),
                                                    FIELD(approach_standoff_m),
                                                    FIELD(max_standing_slope_deg),
                                                    FIELD(approach_min_advance_m),
                                                    FIELD(approach_shadow_m),
                                                    FIELD(approach_speed_mps) };
  return t;
}
const FieldTable<ScanRegistrationParams>& registrationFields()
{
  static const FieldTable<ScanRegistrationParams> t = {
    FIELD(enabled),           FIELD(search_m),       FIELD(step_m),        FIELD(radius_m),
    FIELD(min_height_m),      FIELD(moved_memory_s), FIELD(moved_apart_m), FIELD(moved_min_rise_m),
    FIELD(moved_radius_m),    FIELD(max_points),     FIELD(min_points),    FIELD(min_improvement),
    FIELD(min_sectors_apart), FIELD(gain),           FIELD(max_rate_mps)
  };
  return t;
}

#undef FIELD

template <typename Params>
Params fromKwargs(const FieldTable<Params>& table, const py::kwargs& kwargs, const char* what)
{
  Params p;
  for (const auto& item : kwargs)
  {
    const std::string key = item.first.cast<std::string>();
    const auto it = table.find(key);
    if (it == table.end())
    {
      std::string names;
      for (const auto& f : table)
        names += (names.empty() ? "" : ", ") + f.first;
      throw py::type_error(std::string(what) + ": unknown parameter '" + key + "'; accepted: " + names);
    }
    try
    {
      it->second(p, item.second);
    }
    catch (const py::cast_error&)
    {
      throw py::type_error(std::string(what) + ": parameter '" + key + "' has the wrong type");
    }
  }
  return p;
}

using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;

// Float32 [n, 3] (more columns ignored) or None/empty -> a view (the array must outlive the call).
PointsView asPoints(const py::object& obj, FloatArray& keep, const char* name)
{
  if (obj.is_none())
    return PointsView();
  keep = FloatArray::ensure(obj);
  if (!keep || (keep.size() > 0 && (keep.ndim() != 2 || keep.shape(1) < 3)))
    throw py::value_error(std::string(name) + " must be a float array [n, >= 3] with x, y, z in the first columns");
  if (keep.size() == 0)
    return PointsView();
  return PointsView{ keep.data(), static_cast<std::size_t>(keep.shape(0)), static_cast<std::size_t>(keep.shape(1)) };
}

template <typename T>
py::array_t<T> gridArray(const std::vector<T>& v, int n)
{
  py::array_t<T> out(std::vector<py::ssize_t>{ n, n });
  std::copy(v.begin(), v.end(), out.mutable_data());
  return out;
}

// A map layer in window order.
template <typename T, typename F>
py::array_t<T> windowLayer(const TerrainMap& map, F&& value)
{
  const int n = map.size();
  py::array_t<T> out(std::vector<py::ssize_t>{ n, n });
  auto a = out.template mutable_unchecked<2>();
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c)
      a(r, c) = value(map.storageIndex(r, c));
  return out;
}

py::dict layers(const TerrainMap& map)
{
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const auto& gc = map.groundCountLayer();
  const auto& count = map.countLayer();
  py::dict d;
  d["ground"] = windowLayer<float>(map, [&](std::size_t i) { return gc[i] > 0 ? map.groundLayer()[i] : nan; });
  d["obstacle_min_z"] =
      windowLayer<float>(map, [&](std::size_t i) { return count[i] > gc[i] ? map.obstacleMinZLayer()[i] : nan; });
  d["obstacle_max_z"] =
      windowLayer<float>(map, [&](std::size_t i) { return count[i] > gc[i] ? map.obstacleMaxZLayer()[i] : nan; });
  d["upper_bound"] = windowLayer<float>(map, [&](std::size_t i) { return map.upperBoundLayer()[i]; });
  d["ground_count"] = windowLayer<std::uint32_t>(map, [&](std::size_t i) { return gc[i]; });
  d["count"] = windowLayer<std::uint32_t>(map, [&](std::size_t i) { return count[i]; });
  d["last_seen"] = windowLayer<double>(map, [&](std::size_t i) { return map.lastSeenLayer()[i]; });
  d["origin"] = py::make_tuple(map.originX(), map.originY());
  d["resolution"] = map.resolution();
  return d;
}

py::dict gridDict(const TraversabilityGrid& g)
{
  py::dict d;
  d["cost"] = gridArray(g.cost, g.size);
  std::vector<std::uint8_t> cls(g.cls.size());
  for (std::size_t i = 0; i < cls.size(); ++i)
    cls[i] = static_cast<std::uint8_t>(g.cls[i]);
  d["cls"] = gridArray(cls, g.size);
  d["step_m"] = gridArray(g.step_m, g.size);
  d["slope_deg"] = gridArray(g.slope_deg, g.size);
  d["roughness_m"] = gridArray(g.roughness_m, g.size);
  d["height_m"] = gridArray(g.height_m, g.size);
  d["origin"] = py::make_tuple(g.origin_x, g.origin_y);
  d["resolution"] = g.resolution_m;
  return d;
}

std::vector<Eigen::Vector2d> asPath(const py::object& obj)
{
  std::vector<Eigen::Vector2d> out;
  if (obj.is_none())
    return out;
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a || (a.size() > 0 && (a.ndim() != 2 || a.shape(1) < 2)))
    throw py::value_error("global_path must be an array [n, >= 2] of x, y (odom, metres)");
  if (a.size() == 0)
    return out;
  const auto v = a.unchecked<2>();
  for (py::ssize_t i = 0; i < v.shape(0); ++i)
    out.emplace_back(v(i, 0), v(i, 1));
  return out;
}

py::array_t<double> pathArray(const std::vector<Eigen::Vector2d>& path)
{
  py::array_t<double> out({ static_cast<py::ssize_t>(path.size()), static_cast<py::ssize_t>(2) });
  auto a = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < path.size(); ++i)
  {
    a(static_cast<py::ssize_t>(i), 0) = path[i].x();
    a(static_cast<py::ssize_t>(i), 1) = path[i].y();
  }
  return out;
}

template <typename Core, typename Params>
std::unique_ptr<Core> make(const FieldTable<Params>& table, const py::kwargs& kw, const char* what)
{
  try
  {
    return std::make_unique<Core>(fromKwargs(table, kw, what));
  }
  catch (const std::invalid_argument& e)
  {
    throw py::value_error(e.what());
  }
}

// pybind11 before 2.12 reads NumPy 1's array descriptors (see lidar_local_corrector.core): refuse NumPy 2.
void requireSupportedNumpy()
{
#if PYBIND11_VERSION_MAJOR == 2 && PYBIND11_VERSION_MINOR < 12
  // Spelled for every pybind11 2.x (py::module_ and py::import_error are 2.6+; Noetic's is 2.4): PYBIND11_MODULE
  // turns an exception of the module's initialisation into ImportError with its message.
  const std::string version = py::module::import("numpy").attr("__version__").cast<std::string>();
  if (!version.empty() && version[0] != '0' && version[0] != '1')
    throw std::runtime_error("terrain_local_planner.core is built with pybind11 < 2.12, which does not support NumPy " +
                             version + "; run with Debian's /usr/bin/python3 (NumPy 1), as the workspace's scripts do");
#endif
}
}  // namespace

PYBIND11_MODULE(core, m)
{
  requireSupportedNumpy();
  m.doc() = "Method `fused` cores: rolling terrain map, traversability, local planner (C++)";

  py::class_<TerrainMap>(m, "TerrainMap", "Robot-centred rolling terrain grid in odom (TerrainMapParams as keywords).")
      .def(py::init([](const py::kwargs& kw) { return make<TerrainMap>(mapFields(), kw, "TerrainMap"); }))
      .def("move_to", &TerrainMap::moveTo, py::arg("x"), py::arg("y"),
           "Centre the window on (x, y) (odom, m); rows/columns that leave are cleared.")
      .def(
          "update",
          [](TerrainMap& map, const py::object& ground, const py::object& obstacle, std::array<double, 3> origin,
             double stamp, const py::object& no_return) {
            FloatArray kg, ko, kn;
            const PointsView g = asPoints(ground, kg, "ground"), o = asPoints(obstacle, ko, "obstacle");
            const PointsView n = asPoints(no_return, kn, "no_return_directions");
            UpdateStats s;
            {
              py::gil_scoped_release release;
              try
              {
                s = map.update(g, o, Eigen::Vector3d(origin[0], origin[1], origin[2]), stamp, n);
              }
              catch (const std::invalid_argument& e)
              {
                py::gil_scoped_acquire acquire;
                throw py::value_error(e.what());
              }
            }
            py::dict d;
            d["points_binned"] = s.points_binned;
            d["points_outside"] = s.points_outside;
            d["rays_walked"] = s.rays_walked;
            d["cells_visited"] = s.cells_visited;
            d["cells_expired"] = s.cells_expired;
            d["cells_cleared"] = s.cells_cleared;
            return d;
          },
          py::arg("ground"), py::arg("obstacle"), py::arg("sensor_origin"), py::arg("stamp"),
          py::arg("no_return_directions") = py::none(),
          "Add a cloud (odom, float [n, 3] ground and obstacle returns, sensor origin xyz, stamp in s, optional "
          "unit directions of beams without return); returns counters.")
      .def("assume_ground", &TerrainMap::assumeGround, py::arg("x"), py::arg("y"), py::arg("z"), py::arg("radius_m"),
           py::arg("stamp"), py::arg("dz_dx") = 0.0, py::arg("dz_dy") = 0.0,
           "Start-up: ground on the plane through z at (x, y) with gradient (dz_dx, dz_dy) in the empty cells "
           "within radius_m of (x, y); returns cells filled.")
      .def("clear", &TerrainMap::clear)
      .def("cleared_near", &TerrainMap::clearedNear, py::arg("x"), py::arg("y"), py::arg("radius_m"), py::arg("since"),
           py::arg("apart_m") = 0.0, py::arg("min_rise_m") = -std::numeric_limits<double>::infinity(),
           "Cells within radius_m of (x, y) whose obstacle returns rays cleared at or after `since` (s), with no "
           "obstacle returns now within apart_m (m), that rose min_rise_m above the clearing ray's end (m): "
           "where something moved (the wrapper's moving bodies).")
      .def("layers", &layers, "Window-ordered numpy layers [row = y, col = x] and the origin.")
      .def_property_readonly("size", &TerrainMap::size)
      .def_property_readonly("resolution", &TerrainMap::resolution)
      .def_property_readonly("origin", [](const TerrainMap& m) { return py::make_tuple(m.originX(), m.originY()); })
      .def_property_readonly("robot", [](const TerrainMap& m) { return py::make_tuple(m.robot().x(), m.robot().y()); });

  py::class_<Traversability>(m, "Traversability", "Traversability of a TerrainMap (TraversabilityParams as keywords).")
      .def(py::init([](const py::kwargs& kw) { return make<Traversability>(travFields(), kw, "Traversability"); }))
      .def(
          "compute",
          [](Traversability& t, const TerrainMap& map, double stopping_distance_m, const py::object& prior,
             std::array<double, 2> prior_origin, double prior_resolution_m, bool layers) -> py::object {
            FloatArray keep;
            PriorGrid pg;
            if (!prior.is_none())
            {
              keep = FloatArray::ensure(prior);
              if (!keep || keep.ndim() != 2)
                throw py::value_error("prior must be a 2-D float array [rows = y, cols = x] of costs");
              pg = PriorGrid{ keep.data(),
                              static_cast<int>(keep.shape(0)),
                              static_cast<int>(keep.shape(1)),
                              prior_origin[0],
                              prior_origin[1],
                              prior_resolution_m };
            }
            {
              py::gil_scoped_release release;
              try
              {
                t.compute(map, stopping_distance_m, prior.is_none() ? nullptr : &pg);
              }
              catch (const std::invalid_argument& e)
              {
                py::gil_scoped_acquire acquire;
                throw py::value_error(e.what());
              }
            }
            if (!layers)
              return py::none();  // what the nodelet does: no copy of the grid (benchmarks time the core alone)
            return gridDict(t.grid());
          },
          py::arg("map"), py::arg("stopping_distance_m") = 0.0, py::arg("prior") = py::none(),
          py::arg("prior_origin") = std::array<double, 2>{ 0.0, 0.0 }, py::arg("prior_resolution_m") = 1.0,
          py::arg("layers") = true,
          "Compute the grid; returns numpy arrays cost (+inf lethal), cls, step_m, slope_deg, roughness_m, height_m "
          "(layers=False: None, the grid stays readable with grid()).")
      .def("grid", [](const Traversability& t) { return gridDict(t.grid()); });

  m.attr("CELL_CLASSES") =
      py::make_tuple("FREE", "STEP", "SLOPE", "NEGATIVE", "UNKNOWN_NEAR", "UNKNOWN_FAR", "SUPPORTED");

  py::class_<ScanRegistration>(m, "ScanRegistration",
                               "Scan-to-map registration of obstacle returns (ScanRegistrationParams as keywords).")
      .def(py::init(
          [](const py::kwargs& kw) { return make<ScanRegistration>(registrationFields(), kw, "ScanRegistration"); }))
      .def(
          "update",
          [](ScanRegistration& reg, const TerrainMap& map, const py::object& obstacle, std::array<double, 2> robot,
             double stamp) {
            FloatArray ko;
            const PointsView o = asPoints(obstacle, ko, "obstacle");
            Eigen::Vector2d applied;
            {
              py::gil_scoped_release release;
              applied = reg.update(map, o, Eigen::Vector2d(robot[0], robot[1]), stamp);
            }
            return py::make_tuple(applied.x(), applied.y());
          },
          py::arg("terrain_map"), py::arg("obstacle"), py::arg("robot"), py::arg("stamp"),
          "Match obstacle returns (float [n, 3], corrected odom) against the map before they are added; returns the "
          "shift (dx, dy) in m added to offset (shift this scan's points by it).")
      .def_property_readonly("offset",
                             [](const ScanRegistration& r) { return py::make_tuple(r.offset().x(), r.offset().y()); })
      .def_property_readonly("stats",
                             [](const ScanRegistration& r) {
                               const RegistrationStats& s = r.stats();
                               py::dict d;
                               d["points"] = s.points;
                               d["supported"] = s.supported;
                               d["score_zero"] = s.score_zero;
                               d["score_best"] = s.score_best;
                               d["best"] = py::make_tuple(s.best.x(), s.best.y());
                               d["applied"] = py::make_tuple(s.applied.x(), s.applied.y());
                               d["matched"] = s.matched;
                               d["sectors_better"] = s.sectors_better;
                               d["sectors_worse"] = s.sectors_worse;
                               d["sectors_apart"] = s.sectors_apart;
                               return d;
                             })
      .def("reset", &ScanRegistration::reset);

  py::class_<LocalPlanner>(m, "LocalPlanner",
                           "A* local planner with the no-path state machine (LocalPlannerParams as keywords).")
      .def(py::init([](const py::kwargs& kw) { return make<LocalPlanner>(plannerFields(), kw, "LocalPlanner"); }))
      .def(
          "plan",
          [](LocalPlanner& p, const Traversability& t, std::array<double, 2> robot, double now,
             const py::object& global_path) {
            const std::vector<Eigen::Vector2d> path = asPath(global_path);
            LocalPlan out;
            {
              py::gil_scoped_release release;
              try
              {
                out = p.plan(t.grid(), Eigen::Vector2d(robot[0], robot[1]), now, path);
              }
              catch (const std::invalid_argument& e)
              {
                py::gil_scoped_acquire acquire;
                throw py::value_error(e.what());
              }
            }
            py::dict d;
            d["state"] = toString(out.state);
            d["path"] = pathArray(out.path);
            d["reverse"] = out.reverse;
            d["speed_limit_mps"] = out.speed_limit_mps;
            d["free_distance_m"] = out.free_distance_m;
            d["max_slope_deg"] = out.max_slope_deg;
            d["hazard_distance_m"] = out.hazard_distance_m;
            d["cost"] = out.cost;
            d["expansions"] = out.expansions;
            d["goals"] = out.goals;
            d["reason"] = out.reason;
            return d;
          },
          py::arg("traversability"), py::arg("robot"), py::arg("now"), py::arg("global_path"),
          "Plan on the traversability's last grid from robot (x, y) at time now (s) to the global path [n, 2].")
      .def("stopping_distance", &LocalPlanner::stoppingDistance, py::arg("speed_mps"))
      .def("reset", &LocalPlanner::reset)
      .def("planned_cost", [](const LocalPlanner& p) {
        const auto& c = p.plannedCost();
        const int n = static_cast<int>(std::lround(std::sqrt(static_cast<double>(c.size()))));
        return gridArray(c, n);
      });
}
