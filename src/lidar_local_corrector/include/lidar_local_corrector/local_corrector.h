// The corrector's local pipeline without ROS (paper section III.B.2-3): the obstacle points' heights above
// the ground plane, the slope monitor on its normal (eq. 4-6), the obstacle memory at the vehicle's pose,
// the steering (eq. 7-12) and the checks on its output. The LocalCorrector nodelet converts messages and
// TF and calls this class; the Python binding (core.LocalCorrector) and the benchmarks call the same.
#pragma once

#include "lidar_local_corrector/ground_segmenter.h"  // CloudView
#include "lidar_local_corrector/obstacle_memory.h"
#include "lidar_local_corrector/obstacle_steering.h"
#include "lidar_local_corrector/slope_monitor.h"

#include <Eigen/Core>

#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace lidar_local_corrector
{

struct LocalCorrectorParams
{
  SlopeMonitorParams slope;         // eq. 4-6, Algorithm 1
  ObstacleSteeringParams steering;  // eq. 7-12 and the steering's extensions
  ObstacleMemoryParams memory;      // the blind-zone memory; its min_height is not used: the memory keeps
                                    // exactly what the corridor counts (steering.min_obstacle_height)
};
// "" or the message of the first part that is invalid (slope, steering, memory), naming the field.
std::string validate(const LocalCorrectorParams& params);

// The ground plane of one cloud, n.p + offset = 0 in base_link, as GroundSegmentation publishes it.
struct CorrectorPlane
{
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();  // any length > 0; heights are taken along n / |n|
  double offset = 0.0;  // the plane's offset (for a unit normal: minus the ground height at the origin) [m]
  bool valid = true;    // false: the segmentation found no plane in the cloud (reason says why)
  std::string reason;   // why not valid
};

struct CorrectorInput
{
  CloudView points;  // the cloud's obstacle (non-ground) points, xyz float32 in base_link [m]
  CorrectorPlane plane;
  // The vehicle in the memory's fixed frame (odom) at `stamp`; any non-finite field: no pose, the memory
  // forgets everything and only this cloud counts.
  Pose2D pose{ std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0 };
  double stamp = 0.0;  // the cloud's time [s]: when the remembered points were seen
  double now = 0.0;    // the clock the commands are issued on [s]: the emergency timers, the side memory
};

struct CorrectorDecision
{
  enum Status
  {
    DECIDED = 0,             // steering holds the decision
    NO_PLANE = 1,            // the plane is not valid
    BAD_PLANE = 2,           // obstacle points but a zero or non-finite plane normal: no heights
    BAD_NORMAL = 3,          // the slope monitor refused the normal (zero or not finite)
    NON_FINITE_COMMAND = 4,  // the steering returned a non-finite v or omega (a bug): stop
  };
  Status status = DECIDED;
  std::string blind_reason;   // not DECIDED: why the corrector cannot decide (BLIND), in words
  SlopeReading slope;         // the slope monitor's last reading (this cloud's unless NO_PLANE/BAD_PLANE)
  SteeringDecision steering;  // the decision (DECIDED and NON_FINITE_COMMAND)
  bool blind() const { return status != DECIDED; }
};

class LocalCorrector
{
public:
  explicit LocalCorrector(const LocalCorrectorParams& params = LocalCorrectorParams());
  ~LocalCorrector();
  LocalCorrector(LocalCorrector&&) noexcept;
  LocalCorrector& operator=(LocalCorrector&&) noexcept;

  // Throws std::invalid_argument naming the bad field. Keeps the slope window (unless its size changes),
  // the emergency sequence and the kept side; clears the obstacle memory.
  void setParams(const LocalCorrectorParams& params);
  const LocalCorrectorParams& params() const;

  // One cloud: heights above the plane, slope update, memory update, steering, output check.
  const CorrectorDecision& decide(const CorrectorInput& input);
  // The points of the last decision, base_link with heights: this cloud's finite ones + the remembered.
  const std::vector<ObstaclePoint>& points() const;
  const SlopeReading& lastSlope() const;  // the slope monitor's last reading (for BLIND states)
  void reset();  // empties the slope window and the memory, leaves any emergency, forgets the kept side

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

std::string toString(CorrectorDecision::Status status);

}  // namespace lidar_local_corrector
