#include "plane_moments.h"

#include <Eigen/Eigenvalues>

namespace lidar_local_corrector
{

Eigen::Matrix3d PlaneMoments::covariance(Eigen::Vector3d& mean) const
{
  const Eigen::Vector3d m = Eigen::Vector3d(sx, sy, sz) / n;
  Eigen::Matrix3d outer;
  outer << xx, xy, xz, xy, yy, yz, xz, yz, zz;
  mean = m + pivot;
  return outer / n - m * m.transpose();
}

bool PlaneMoments::fit(GroundPlane& plane) const
{
  if (n < 3)
    return false;
  Eigen::Vector3d mean;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance(mean));
  if (solver.info() != Eigen::Success)
    return false;
  Eigen::Vector3d normal = solver.eigenvectors().col(0);
  if (!normal.allFinite() || normal.norm() < 0.5)
    return false;
  if (normal.z() < 0.0)
    normal = -normal;
  plane.normal = normal.normalized().cast<float>();
  plane.offset = static_cast<float>(-normal.normalized().dot(mean));
  plane.valid = true;
  return true;
}

bool PlaneMoments::spansPlane() const
{
  if (n < 3)
    return false;
  Eigen::Vector3d mean;
  const Eigen::Vector3d ev =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(covariance(mean), Eigen::EigenvaluesOnly).eigenvalues();
  return ev.allFinite() && ev[1] > 1e-6;
}

float LowestValues::mean() const
{
  double sum = 0.0;
  for (float v : heap_)
    sum += v;
  return static_cast<float>(sum / static_cast<double>(heap_.size()));
}

}  // namespace lidar_local_corrector
