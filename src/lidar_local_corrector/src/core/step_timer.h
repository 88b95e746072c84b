// Wall time of consecutive steps (internal): the step timings of a Segmentation.
#pragma once

#include <chrono>

namespace lidar_local_corrector
{

class StepTimer
{
public:
  // Seconds since the previous endStep() (or construction); the next step starts now.
  double endStep()
  {
    const auto now = std::chrono::steady_clock::now();
    const double seconds = std::chrono::duration<double>(now - start_).count();
    start_ = now;
    return seconds;
  }

private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace lidar_local_corrector
