#include "lidar_local_corrector/local_corrector.h"

#include <cmath>
#include <stdexcept>

namespace lidar_local_corrector
{

namespace
{

// The memory keeps exactly what the corridor test counts.
ObstacleMemoryParams memoryParams(const LocalCorrectorParams& p)
{
  ObstacleMemoryParams m = p.memory;
  m.min_height = p.steering.min_obstacle_height;
  return m;
}

}  // namespace

struct LocalCorrector::Impl
{
  explicit Impl(const LocalCorrectorParams& p)
      : params(p), slope(p.slope), steering(p.steering), memory(memoryParams(p))
  {}

  bool heightsAbovePlane(const CloudView& view, const CorrectorPlane& plane);
  CorrectorDecision& blind(CorrectorDecision::Status status, const std::string& reason);

  LocalCorrectorParams params;
  SlopeMonitor slope;
  ObstacleSteering steering;
  ObstacleMemory memory;
  std::vector<ObstaclePoint> current;  // reused: this cloud's points with heights
  std::vector<ObstaclePoint> merged;   // reused: current + the remembered points
  CorrectorDecision decision;          // the last one (reused strings)
};

std::string toString(CorrectorDecision::Status status)
{
  switch (status)
  {
    case CorrectorDecision::DECIDED:
      return "DECIDED";
    case CorrectorDecision::NO_PLANE:
      return "NO_PLANE";
    case CorrectorDecision::BAD_PLANE:
      return "BAD_PLANE";
    case CorrectorDecision::BAD_NORMAL:
      return "BAD_NORMAL";
    case CorrectorDecision::NON_FINITE_COMMAND:
      return "NON_FINITE_COMMAND";
  }
  return "UNKNOWN";
}

std::string validate(const LocalCorrectorParams& p)
{
  std::string error = validate(p.slope);
  if (error.empty())
    error = validate(p.steering);
  if (error.empty())
    error = validate(memoryParams(p));
  return error;
}

LocalCorrector::LocalCorrector(const LocalCorrectorParams& params)
{
  const std::string error = validate(params);
  if (!error.empty())
    throw std::invalid_argument("LocalCorrectorParams: " + error);
  impl_ = std::make_unique<Impl>(params);
}
LocalCorrector::~LocalCorrector() = default;
LocalCorrector::LocalCorrector(LocalCorrector&&) noexcept = default;
LocalCorrector& LocalCorrector::operator=(LocalCorrector&&) noexcept = default;

void LocalCorrector::setParams(const LocalCorrectorParams& params)
{
  const std::string error = validate(params);
  if (!error.empty())
    throw std::invalid_argument("LocalCorrectorParams: " + error);
  impl_->params = params;
  impl_->slope.setParams(params.slope);
  impl_->steering.setParams(params.steering);
  impl_->memory.setParams(memoryParams(params));
}

const LocalCorrectorParams& LocalCorrector::params() const
{
  return impl_->params;
}
const std::vector<ObstaclePoint>& LocalCorrector::points() const
{
  return impl_->merged;
}
const SlopeReading& LocalCorrector::lastSlope() const
{
  return impl_->slope.last();
}

void LocalCorrector::reset()
{
  impl_->slope.reset();
  impl_->steering.reset();
  impl_->memory.clear();
  impl_->current.clear();
  impl_->merged.clear();
}

// Non-ground points with their signed height above the plane (dropping non-finite ones); false when
// there are points but the normal gives no heights.
bool LocalCorrector::Impl::heightsAbovePlane(const CloudView& view, const CorrectorPlane& plane)
{
  current.clear();
  if (view.size == 0)
    return true;
  const float norm = plane.normal.norm();
  if (!(norm > 0.0f) || !std::isfinite(norm))
    return false;
  const Eigen::Vector3f unit = plane.normal / norm;
  const float offset = static_cast<float>(plane.offset) / norm;
  current.reserve(view.size);
  for (std::size_t i = 0; i < view.size; ++i)
  {
    const Eigen::Vector3f p = view.point(i);
    const ObstaclePoint o{ p.x(), p.y(), unit.dot(p) + offset };  // signed height above n.x + d = 0 (eq. 3)
    if (std::isfinite(o.x) && std::isfinite(o.y) && std::isfinite(o.h))
      current.push_back(o);
  }
  return true;
}

CorrectorDecision& LocalCorrector::Impl::blind(CorrectorDecision::Status status, const std::string& reason)
{
  decision.status = status;
  decision.blind_reason = reason;
  decision.slope = slope.last();
  return decision;
}

const CorrectorDecision& LocalCorrector::decide(const CorrectorInput& in)
{
  Impl& m = *impl_;
  m.decision = CorrectorDecision();
  if (!in.plane.valid)
    return m.blind(CorrectorDecision::NO_PLANE, "no ground plane: " + in.plane.reason);
  // The message of the nodelet's unreadable-cloud case, which it shares.
  if (!m.heightsAbovePlane(in.points, in.plane))
    return m.blind(CorrectorDecision::BAD_PLANE, "unusable obstacle cloud (no x/y/z fields)");
  m.memory.update(m.current, in.pose, in.stamp, m.merged);
  const SlopeReading slope = m.slope.update(in.plane.normal);
  if (!slope.valid)
    return m.blind(CorrectorDecision::BAD_NORMAL, "ground plane normal is zero or not finite");
  m.decision.steering = m.steering.decide(m.merged, slope, in.now);
  m.decision.slope = slope;
  const SteeringDecision& d = m.decision.steering;
  if (!std::isfinite(d.v) || !std::isfinite(d.omega))
    return m.blind(CorrectorDecision::NON_FINITE_COMMAND, "non-finite command from ObstacleSteering");
  return m.decision;
}

}  // namespace lidar_local_corrector
