// A Linux PM QoS request on /dev/cpu_dma_latency, held as long as the object lives: the kernel keeps
// idle CPUs out of the idle states that take longer than the bound to wake up. A real-time loop that
// sleeps between sensor frames otherwise pays for the wake-up (on a VM, a halted vCPU comes back
// slower) on every frame. System-wide while held; needs write access to /dev/cpu_dma_latency (root,
// or a udev rule for the robot's user).
#pragma once

#include <string>

namespace lidar_local_corrector
{
namespace ros_wrap
{

class CpuLatencyRequest
{
public:
  CpuLatencyRequest() = default;
  ~CpuLatencyRequest();
  CpuLatencyRequest(const CpuLatencyRequest&) = delete;
  CpuLatencyRequest& operator=(const CpuLatencyRequest&) = delete;

  // Asks for at most max_latency_us (>= 0) of CPU wake-up latency; a negative bound releases the
  // request. Returns "" or why the request could not be made, with the fix.
  std::string request(int max_latency_us);
  bool held() const { return fd_ >= 0; }

private:
  void release();
  int fd_ = -1;
};

}  // namespace ros_wrap
}  // namespace lidar_local_corrector
