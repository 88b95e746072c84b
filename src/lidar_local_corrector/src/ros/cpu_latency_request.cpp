#include "lidar_local_corrector/ros/cpu_latency_request.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>

namespace lidar_local_corrector
{
namespace ros_wrap
{

namespace
{
constexpr const char* kDevice = "/dev/cpu_dma_latency";
}

CpuLatencyRequest::~CpuLatencyRequest()
{
  release();
}

void CpuLatencyRequest::release()
{
  if (fd_ >= 0)
    ::close(fd_);  // closing the file ends the request
  fd_ = -1;
}

std::string CpuLatencyRequest::request(int max_latency_us)
{
  release();
  if (max_latency_us < 0)
    return "";
  const int fd = ::open(kDevice, O_WRONLY | O_CLOEXEC);
  if (fd < 0)
  {
    return std::string("cannot open ") + kDevice + " (" + std::strerror(errno) +
           "); run as root, give the robot's user write access with a udev rule, or set "
           "cpu_dma_latency_us to -1";
  }
  const std::int32_t value = max_latency_us;
  if (::write(fd, &value, sizeof(value)) != static_cast<ssize_t>(sizeof(value)))
  {
    const std::string error = std::strerror(errno);
    ::close(fd);
    return std::string("cannot write ") + kDevice + " (" + error + ")";
  }
  fd_ = fd;
  return "";
}

}  // namespace ros_wrap
}  // namespace lidar_local_corrector
