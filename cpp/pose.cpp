// vpPose behind vs_pose_compute.
#include "shim_common.hpp"

#include <limits>

#include <visp3/core/vpPoint.h>
#include <visp3/vision/vpPose.h>

namespace {

vpPose pose_of(const double *points, const double *image, size_t n) {
  vpPose pose;
  for (size_t i = 0; i < n; ++i) {
    vpPoint p(points[3 * i], points[3 * i + 1], points[3 * i + 2]);
    p.set_x(image[2 * i]);
    p.set_y(image[2 * i + 1]);
    pose.addPoint(p);
  }
  return pose;
}

// ViSP's non-linear refinement (VIRTUAL_VS) from cMo, written to c_m_o with its residual.
void refine_into(vpPose &pose, vpHomogeneousMatrix &cMo, double c_m_o[16], double *residual) {
  pose.computePose(vpPose::VIRTUAL_VS, cMo);
  vs::from_homogeneous(cMo, c_m_o);
  *residual = pose.computeResidual(cMo);
}

}  // namespace

extern "C" {

int vs_pose_compute(const double *points, const double *image, size_t n, double c_m_o[16], double *residual,
                    vs_error *err) {
  VS_REQUIRE(points != nullptr && image != nullptr && c_m_o != nullptr && residual != nullptr, err,
             "null input or output");
  VS_TRY {
    vpPose pose = pose_of(points, image, n);
    // ViSP 3.5 has no DEMENTHON_LAGRANGE_VIRTUAL_VS: run both linear methods, keep the better
    // one as the start of the non-linear refinement. A method that throws is skipped; if
    // both throw, the last exception is the one reported.
    vpHomogeneousMatrix best;
    double best_residual = std::numeric_limits<double>::infinity();
    bool found = false;
    for (vpPose::vpPoseMethodType method : {vpPose::DEMENTHON, vpPose::LAGRANGE}) {
      vpHomogeneousMatrix candidate;
      try {
        if (!pose.computePose(method, candidate)) continue;
      } catch (const vpException &) {
        if (method == vpPose::LAGRANGE && !found) throw;
        continue;
      }
      double r = pose.computeResidual(candidate);
      if (r == r && r < best_residual) {
        best = candidate;
        best_residual = r;
        found = true;
      }
    }
    if (!found) return vs::fail(err, VS_POSE, 0, "no linear pose method gave a solution");
    refine_into(pose, best, c_m_o, residual);
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_pose_refine(const double *points, const double *image, size_t n, double c_m_o[16], double *residual,
                   vs_error *err) {
  VS_REQUIRE(points != nullptr && image != nullptr && c_m_o != nullptr && residual != nullptr, err,
             "null input or output");
  VS_TRY {
    vpPose pose = pose_of(points, image, n);
    vpHomogeneousMatrix cMo = vs::to_homogeneous(c_m_o);
    refine_into(pose, cMo, c_m_o, residual);
    return vs::ok(err);
  }
  VS_CATCH(err)
}

}  // extern "C"
