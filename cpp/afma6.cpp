// vpAfma6 kinematic model (no driver) behind vs_afma6.
#include "shim_common.hpp"

#include <visp3/core/vpVelocityTwistMatrix.h>
#include <visp3/robot/vpAfma6.h>

struct vs_afma6 {
  vpAfma6 model;
};

extern "C" {

int vs_afma6_new(vs_afma6 **out, vs_error *err) {
  VS_REQUIRE(out != nullptr, err, "output handle pointer is null");
  VS_TRY {
    *out = new vs_afma6();
    return vs::ok(err);
  }
  VS_CATCH(err)
}

void vs_afma6_free(vs_afma6 *r) {
  try {
    delete r;
  } catch (...) {
  }
}

int vs_afma6_f_m_c(const vs_afma6 *r, const double q[6], double f_m_c[16], vs_error *err) {
  VS_REQUIRE(r != nullptr && q != nullptr && f_m_c != nullptr, err, "null robot, joints or output");
  VS_TRY {
    vpHomogeneousMatrix fMc;
    r->model.get_fMc(vs::to_column(q, 6), fMc);
    vs::from_homogeneous(fMc, f_m_c);
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_afma6_f_m_e(const vs_afma6 *r, const double q[6], double f_m_e[16], vs_error *err) {
  VS_REQUIRE(r != nullptr && q != nullptr && f_m_e != nullptr, err, "null robot, joints or output");
  VS_TRY {
    vpHomogeneousMatrix fMe;
    r->model.get_fMe(vs::to_column(q, 6), fMe);
    vs::from_homogeneous(fMe, f_m_e);
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_afma6_e_m_c(const vs_afma6 *r, double e_m_c[16], vs_error *err) {
  VS_REQUIRE(r != nullptr && e_m_c != nullptr, err, "null robot or output");
  VS_TRY {
    vs::from_homogeneous(r->model.get_eMc(), e_m_c);
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_afma6_e_j_e(const vs_afma6 *r, const double q[6], double e_j_e[36], vs_error *err) {
  VS_REQUIRE(r != nullptr && q != nullptr && e_j_e != nullptr, err, "null robot, joints or output");
  VS_TRY {
    vpMatrix eJe;
    r->model.get_eJe(vs::to_column(q, 6), eJe);
    VS_REQUIRE(eJe.getRows() == 6 && eJe.getCols() == 6, err, "eJe is not 6x6");
    vs::from_matrix(eJe, e_j_e);
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_afma6_c_v_e(const vs_afma6 *r, double c_v_e[36], vs_error *err) {
  VS_REQUIRE(r != nullptr && c_v_e != nullptr, err, "null robot or output");
  VS_TRY {
    vpVelocityTwistMatrix cVe;
    r->model.get_cVe(cVe);
    vs::from_matrix(cVe, c_v_e);
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_afma6_joint_limits(const vs_afma6 *r, double q_min[6], double q_max[6], vs_error *err) {
  VS_REQUIRE(r != nullptr && q_min != nullptr && q_max != nullptr, err, "null robot or output");
  VS_TRY {
    vs::from_column(r->model.getJointMin(), q_min);
    vs::from_column(r->model.getJointMax(), q_max);
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_afma6_inverse(const vs_afma6 *r, const double f_m_c[16], double q[6], int *solutions, vs_error *err) {
  VS_REQUIRE(r != nullptr && f_m_c != nullptr && q != nullptr && solutions != nullptr, err,
             "null robot, pose, joints or output");
  VS_TRY {
    vpColVector joints = vs::to_column(q, 6);
    {
      // ViSP prints "No solution..." when the pose is out of reach, verbose off or not.
      std::lock_guard<std::mutex> lock(vs::capture_mutex());
      vs::CapturedStreams quiet;
      *solutions = r->model.getInverseKinematics(vs::to_homogeneous(f_m_c), joints, true, false);
    }
    if (*solutions > 0) vs::from_column(joints, q);
    return vs::ok(err);
  }
  VS_CATCH(err)
}

}  // extern "C"
