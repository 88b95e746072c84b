// The machinery under both segmentation modes' plane fits (internal, not installed): points as a
// structure of arrays, their first and second moments summed four at a time (SIMD packets), the
// least-squares plane from those moments (eq. 3), and the mean of the k lowest values of a stream (the
// low point reference). Speed-ups only: the planes and labels are those of the plain scalar loops.
#pragma once

#include "lidar_local_corrector/ground_segmenter.h"

#include <Eigen/Core>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

namespace lidar_local_corrector
{

// Packets are GCC/Clang vector types: SSE on x86-64, NEON on ARM, plain scalars elsewhere; their
// comparisons give lane masks (-1 / 0), so the ground band test has no branch (Eigen's Array4f evaluates
// `&&` and select() lane by lane, with branches).
typedef float Packet __attribute__((vector_size(16)));
typedef std::int32_t PacketMask __attribute__((vector_size(16)));
constexpr int kLanes = 4;
constexpr int kBlock = 256;  // points per float partial sum before it is added into the double sums

inline Packet loadPacket(const float* p)
{
  Packet v;
  std::memcpy(&v, p, sizeof(v));  // unaligned load
  return v;
}

inline double laneSum(const Packet& v)
{
  return static_cast<double>(v[0]) + static_cast<double>(v[1]) + static_cast<double>(v[2]) + static_cast<double>(v[3]);
}

// Points as a structure of arrays (x, y, z each contiguous), so that plane heights and moments are
// computed a packet of kLanes points at a time. Every array holds kLanes - 1 zeros beyond the points:
// the last packet of a range is loaded whole and its extra lanes are masked out (zeros are finite, so
// masking them gives exact zeros).
struct SoaPoints
{
  std::vector<float> x, y, z;
  void resize(std::size_t n)
  {  // never shrinks the capacity: no allocation once grown
    for (std::vector<float>* v : { &x, &y, &z })
    {
      v->resize(n + kLanes - 1);
      std::fill(v->begin() + static_cast<long>(n), v->end(), 0.0f);
    }
  }
  void set(std::size_t k, const Eigen::Vector3f& q)
  {
    x[k] = q.x();
    y[k] = q.y();
    z[k] = q.z();
  }
  Eigen::Vector3f point(std::size_t k) const { return { x[k], y[k], z[k] }; }
};

// First and second moments of points about a pivot (one pass, no copy); the plane is the eigenvector of
// the smallest eigenvalue of their covariance. Moments about a pivot inside the points (not the origin)
// keep float partial sums exact to micrometres; the sums are double.
struct PlaneMoments
{
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();
  double sx = 0.0, sy = 0.0, sz = 0.0;                                // sums of x, y, z - pivot
  double xx = 0.0, xy = 0.0, xz = 0.0, yy = 0.0, yz = 0.0, zz = 0.0;  // sums of their products
  int n = 0;                                                          // points added

  PlaneMoments() = default;
  explicit PlaneMoments(const Eigen::Vector3f& p) : pivot(p.cast<double>()) {}

  void add(const Eigen::Vector3f& p)
  {
    const Eigen::Vector3d q = p.cast<double>() - pivot;
    sx += q.x();
    sy += q.y();
    sz += q.z();
    xx += q.x() * q.x();
    xy += q.x() * q.y();
    xz += q.x() * q.z();
    yy += q.y() * q.y();
    yz += q.y() * q.z();
    zz += q.z() * q.z();
    ++n;
  }

  // Adds the points k in [first, last) whose height above `plane` lies in (lo, hi), a packet at a time
  // without a branch (the band test is data dependent). The heights are computed as GroundPlane::height
  // does, so the same points pass as in a scalar loop.
  void addBand(const SoaPoints& pts, int first, int last, const GroundPlane& plane, float lo, float hi)
  {
    const float a = plane.normal.x(), b = plane.normal.y(), c = plane.normal.z(), e = plane.offset;
    const float px = static_cast<float>(pivot.x()), py = static_cast<float>(pivot.y()),
                pz = static_cast<float>(pivot.z());
    const Packet lane = { 0.0f, 1.0f, 2.0f, 3.0f }, one = { 1.0f, 1.0f, 1.0f, 1.0f };
    const PacketMask one_bits = (PacketMask)one;  // vector casts reinterpret the bits
    for (int block = first; block < last; block += kBlock)
    {
      const int end = std::min(last, block + kBlock);
      Packet m[10] = {};
      for (int k = block; k < end; k += kLanes)
      {
        const Packet x = loadPacket(pts.x.data() + k), y = loadPacket(pts.y.data() + k),
                     z = loadPacket(pts.z.data() + k);
        const Packet h = a * x + b * y + c * z + e;
        const PacketMask in = (h > lo) & (h < hi) & (lane < static_cast<float>(end - k));
        const Packet w = (Packet)(in & one_bits);  // 1 in the band, else 0
        const Packet dx = x - px, dy = y - py, dz = z - pz;
        const Packet wx = w * dx, wy = w * dy, wz = w * dz;
        m[0] += w;
        m[1] += wx;
        m[2] += wy;
        m[3] += wz;
        m[4] += wx * dx;
        m[5] += wx * dy;
        m[6] += wx * dz;
        m[7] += wy * dy;
        m[8] += wy * dz;
        m[9] += wz * dz;
      }
      n += static_cast<int>(laneSum(m[0]));  // exact: at most kBlock / kLanes per lane
      sx += laneSum(m[1]);
      sy += laneSum(m[2]);
      sz += laneSum(m[3]);
      xx += laneSum(m[4]);
      xy += laneSum(m[5]);
      xz += laneSum(m[6]);
      yy += laneSum(m[7]);
      yz += laneSum(m[8]);
      zz += laneSum(m[9]);
    }
  }

  // Covariance of the points added and their mean (absolute coordinates); n >= 1.
  Eigen::Matrix3d covariance(Eigen::Vector3d& mean) const;

  // Least-squares plane (n.x + d = 0, eq. 3) with n.z >= 0 into plane (valid); false when degenerate
  // (fewer than 3 points, or no unique smallest spread).
  bool fit(GroundPlane& plane) const;

  // The second-largest spread of the points is not ~0 (they span a plane, not a line or a point).
  bool spansPlane() const;
};

// The k smallest values of a stream, in a max-heap of k: once it is full, a value above its top costs one
// comparison. The low point references (mean of the N lowest) without copying or sorting the points.
// The heap's storage is kept between uses (reset() allocates only on the first use).
class LowestValues
{
public:
  void reset(int k)
  {
    k_ = static_cast<std::size_t>(std::max(k, 1));
    heap_.clear();
    heap_.reserve(k_);
  }
  void add(float v)
  {
    if (heap_.size() < k_)
    {
      heap_.push_back(v);  // within the reserved capacity
      std::push_heap(heap_.begin(), heap_.end());
    }
    else if (v < heap_.front())
    {
      std::pop_heap(heap_.begin(), heap_.end());
      heap_.back() = v;
      std::push_heap(heap_.begin(), heap_.end());
    }
  }
  bool empty() const { return heap_.empty(); }
  // Mean of the min(k, values added) smallest values; not empty().
  float mean() const;

private:
  std::vector<float> heap_;
  std::size_t k_ = 1;
};

}  // namespace lidar_local_corrector
