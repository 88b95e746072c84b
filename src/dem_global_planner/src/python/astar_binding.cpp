// pybind11 module dem_global_planner.astar: the C++ A* core, called on numpy grids without copying them.
#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "dem_global_planner/astar.h"

namespace py = pybind11;
using dem_global_planner::AStar;
using dem_global_planner::AStarParams;
using dem_global_planner::AStarResult;
using dem_global_planner::Cell;
using dem_global_planner::CostGrid;

namespace
{
// The grid as a view on the numpy buffer: float32, 2-D, C-contiguous, else TypeError (no silent copy).
CostGrid viewGrid(const py::array& cost)
{
  if (!cost.dtype().is(py::dtype::of<float>()) || cost.ndim() != 2 || !(cost.flags() & py::array::c_style))
    throw py::type_error("cost must be a 2-D C-contiguous float32 array [rows, cols] (got dtype " +
                         std::string(py::str(cost.dtype())) + ", " + std::to_string(cost.ndim()) +
                         " dimensions); pass np.ascontiguousarray(cost, np.float32)");
  return CostGrid{ static_cast<const float*>(cost.data()), static_cast<int>(cost.shape(0)),
                   static_cast<int>(cost.shape(1)) };
}

// (row, col) -> Cell; values beyond int are clamped (they are out of bounds either way, and say so).
Cell toCell(const std::pair<long long, long long>& rc)
{
  const auto clampInt = [](long long v) {
    return static_cast<int>(std::clamp<long long>(v, std::numeric_limits<int>::min(), std::numeric_limits<int>::max()));
  };
  return Cell{ clampInt(rc.first), clampInt(rc.second) };
}

py::tuple cellTuple(Cell c)
{
  return py::make_tuple(c.row, c.col);
}

py::array_t<long long> pathArray(const AStarResult& r)
{
  py::array_t<long long> out({ static_cast<py::ssize_t>(r.path.size()), static_cast<py::ssize_t>(2) });
  auto m = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < r.path.size(); ++i)
  {
    m(i, 0) = r.path[i].row;
    m(i, 1) = r.path[i].col;
  }
  return out;
}

// Plans with one A* object per thread, so repeated calls reuse its buffers. The GIL is released while
// searching; `cost` stays referenced by the caller's frame meanwhile.
AStarResult runPlan(const py::array& cost, const std::pair<long long, long long>& start,
                    const std::pair<long long, long long>& goal, double resolution_m, double cost_weight, bool snap,
                    int snap_radius_cells, int threads)
{
  const CostGrid grid = viewGrid(cost);
  AStarParams params;
  params.resolution_m = resolution_m;
  params.cost_weight = cost_weight;
  params.snap_to_traversable = snap;
  params.snap_radius_cells = snap_radius_cells;
  params.threads = threads;
  thread_local AStar planner;
  try
  {
    planner.setParams(params);
    py::gil_scoped_release release;
    return planner.plan(grid, toCell(start), toCell(goal));
  }
  catch (const std::invalid_argument& e)
  {
    throw py::value_error(e.what());
  }
}

// The keyword defaults are AStarParams' (one definition; test/test_dem_parameters.py checks the docs).
const AStarParams kDefaults;

struct PlanResult  // what plan_detailed returns
{
  py::array_t<long long> path;
  double total_cost;
  std::size_t expansions;
  bool found;
  std::string reason;
  py::tuple start;
  py::tuple goal;
};
}  // namespace

PYBIND11_MODULE(astar, m)
{
  m.doc() =
      "8-connected grid A* (C++ core of dem_global_planner). Step cost from cell a to neighbour b: "
      "step_length_m * (1 + cost_weight * (C_a + C_b) / 2), step_length_m = resolution_m or "
      "resolution_m * sqrt(2); octile heuristic in metres; non-finite cells are impassable.";

  py::class_<PlanResult>(m, "PlanResult", "Result of plan_detailed.")
      .def_readonly("path", &PlanResult::path,
                    "int64 array [n, 2] of (row, col), start..goal inclusive; (0, 2) when not found")
      .def_readonly("total_cost", &PlanResult::total_cost, "sum of step costs, metres-equivalent; inf when not found")
      .def_readonly("expansions", &PlanResult::expansions, "number of cells expanded")
      .def_readonly("found", &PlanResult::found, "True when a path exists")
      .def_readonly("reason", &PlanResult::reason, "why no path was found ('' when found)")
      .def_readonly("start", &PlanResult::start, "(row, col) start actually used, after snapping")
      .def_readonly("goal", &PlanResult::goal, "(row, col) goal actually used, after snapping")
      .def("__repr__", [](const PlanResult& r) {
        return "<PlanResult found=" + std::string(r.found ? "True" : "False") +
               " cells=" + std::to_string(r.path.shape(0)) + " total_cost=" + std::to_string(r.total_cost) +
               " expansions=" + std::to_string(r.expansions) + ">";
      });

  m.def(
      "plan",
      [](const py::array& cost, std::pair<long long, long long> start, std::pair<long long, long long> goal,
         double resolution_m, double cost_weight, bool snap, int snap_radius_cells, int threads) {
        const AStarResult r = runPlan(cost, start, goal, resolution_m, cost_weight, snap, snap_radius_cells, threads);
        return py::make_tuple(pathArray(r), r.found ? r.total_cost : std::numeric_limits<double>::infinity());
      },
      py::arg("cost"), py::arg("start"), py::arg("goal"), py::arg("resolution_m") = kDefaults.resolution_m,
      py::arg("cost_weight") = kDefaults.cost_weight, py::arg("snap") = kDefaults.snap_to_traversable,
      py::arg("snap_radius_cells") = kDefaults.snap_radius_cells, py::arg("threads") = kDefaults.threads,
      R"doc(Plan a least-cost 8-connected path on a cost grid.

cost: C-contiguous float32 array [rows, cols] in raster order (row 0 = north), used without copying;
      values >= 0 (dimensionless, the bundle's cost in [0, 1]); non-finite = impassable.
start, goal: (row, col) cells.
resolution_m: cell side, metres (> 0).
cost_weight: k in the step cost step_length_m * (1 + k * (C_a + C_b) / 2), dimensionless (>= 0).
snap: move an impassable start/goal to the nearest traversable cell within snap_radius_cells (cells).
threads: 1 = unidirectional A*, 2 = exactly optimal parallel bidirectional A* (two threads), 0 (default)
         = 2 on grids of at least AStarParams::bidirectional_min_cells cells, else 1.
Returns (path, total_cost): path int64 [n, 2] of (row, col) from start to goal inclusive and the total
cost in metres-equivalent; no path gives shape (0, 2) and inf.
Raises TypeError for a grid that is not C-contiguous float32, ValueError for start/goal out of bounds or
impassable (when snap is False), negative costs or bad parameters.)doc");

  m.def(
      "plan_detailed",
      [](const py::array& cost, std::pair<long long, long long> start, std::pair<long long, long long> goal,
         double resolution_m, double cost_weight, bool snap, int snap_radius_cells, int threads) {
        const AStarResult r = runPlan(cost, start, goal, resolution_m, cost_weight, snap, snap_radius_cells, threads);
        return PlanResult{ pathArray(r), r.total_cost,       r.expansions,     r.found,
                           r.reason,     cellTuple(r.start), cellTuple(r.goal) };
      },
      py::arg("cost"), py::arg("start"), py::arg("goal"), py::arg("resolution_m") = kDefaults.resolution_m,
      py::arg("cost_weight") = kDefaults.cost_weight, py::arg("snap") = kDefaults.snap_to_traversable,
      py::arg("snap_radius_cells") = kDefaults.snap_radius_cells, py::arg("threads") = kDefaults.threads,
      "Same arguments as plan(); returns a PlanResult with .path .total_cost .expansions .found .reason "
      ".start .goal (start/goal after snapping, (row, col)).");
}
