// vpServo (eye-in-hand PBVS + image points, joint-space form) and vpAdaptiveGain.
#include "shim_common.hpp"

#include <memory>
#include <vector>

#include <visp3/core/vpVelocityTwistMatrix.h>
#include <visp3/visual_features/vpFeaturePoint.h>
#include <visp3/visual_features/vpFeatureThetaU.h>
#include <visp3/visual_features/vpFeatureTranslation.h>
#include <visp3/vs/vpAdaptiveGain.h>
#include <visp3/vs/vpServo.h>

// vpServo::addFeature keeps raw pointers: the features live here, beside the task, and
// never move (unique_ptr), so they outlive every use the task makes of them.
struct vs_servo {
  vpServo task;
  vpFeatureTranslation translation{vpFeatureTranslation::cdMc};
  vpFeatureThetaU rotation{vpFeatureThetaU::cdRc};
  std::vector<std::unique_ptr<vpFeaturePoint> > points;
  std::vector<std::unique_ptr<vpFeaturePoint> > desired_points;
  bool robot_set = false;
  bool computed = false;
};

extern "C" {

int vs_servo_new_pbvs(vs_servo **out, int interaction, size_t points, vs_error *err) {
  VS_REQUIRE(out != nullptr, err, "output handle pointer is null");
  VS_REQUIRE(interaction >= VS_INTERACTION_CURRENT && interaction <= VS_INTERACTION_MEAN, err,
             "interaction must be current (0), desired (1) or mean (2)");
  VS_TRY {
    std::unique_ptr<vs_servo> s(new vs_servo());
    s->task.setServo(vpServo::EYEINHAND_L_cVe_eJe);
    const vpServo::vpServoIteractionMatrixType types[] = {vpServo::CURRENT, vpServo::DESIRED, vpServo::MEAN};
    s->task.setInteractionMatrixType(types[interaction], vpServo::PSEUDO_INVERSE);
    s->translation.buildFrom(vpHomogeneousMatrix());
    s->rotation.buildFrom(vpHomogeneousMatrix());
    s->task.addFeature(s->translation);
    s->task.addFeature(s->rotation);
    for (size_t i = 0; i < points; ++i) {
      s->points.emplace_back(new vpFeaturePoint());
      s->desired_points.emplace_back(new vpFeaturePoint());
      s->points.back()->buildFrom(0, 0, 1);
      s->desired_points.back()->buildFrom(0, 0, 1);
      s->task.addFeature(*s->points.back(), *s->desired_points.back());
    }
    s->task.setLambda(1.0);
    *out = s.release();
    return vs::ok(err);
  }
  VS_CATCH(err)
}

void vs_servo_free(vs_servo *s) {
  try {
    delete s;
  } catch (...) {
  }
}

int vs_servo_set_constant_gain(vs_servo *s, double lambda, vs_error *err) {
  VS_REQUIRE(s != nullptr, err, "null servo");
  VS_REQUIRE(lambda > 0, err, "gain must be positive");
  VS_TRY {
    s->task.setLambda(lambda);
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_servo_set_adaptive_gain(vs_servo *s, double at_zero, double at_infinity, double slope_at_zero,
                               vs_error *err) {
  VS_REQUIRE(s != nullptr, err, "null servo");
  VS_REQUIRE(at_zero > at_infinity && at_infinity > 0 && slope_at_zero > 0, err,
             "adaptive gain needs at_zero > at_infinity > 0 and slope_at_zero > 0");
  VS_TRY {
    s->task.setLambda(at_zero, at_infinity, slope_at_zero);
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_servo_set_robot(vs_servo *s, const double c_v_e[36], const double e_j_e[36], vs_error *err) {
  VS_REQUIRE(s != nullptr && c_v_e != nullptr && e_j_e != nullptr, err, "null servo or matrix");
  VS_TRY {
    vpVelocityTwistMatrix cVe;
    vs::to_matrix(c_v_e, cVe);
    vpMatrix eJe(6, 6);
    vs::to_matrix(e_j_e, eJe);
    s->task.set_cVe(cVe);
    s->task.set_eJe(eJe);
    s->robot_set = true;
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_servo_set_pbvs(vs_servo *s, const double cd_m_c[16], vs_error *err) {
  VS_REQUIRE(s != nullptr && cd_m_c != nullptr, err, "null servo or pose");
  VS_TRY {
    vpHomogeneousMatrix cdMc = vs::to_homogeneous(cd_m_c);
    s->translation.buildFrom(cdMc);
    s->rotation.buildFrom(cdMc);
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_servo_set_point(vs_servo *s, size_t i, double x, double y, double depth, double xd, double yd,
                       double depth_desired, vs_error *err) {
  VS_REQUIRE(s != nullptr, err, "null servo");
  VS_REQUIRE(i < s->points.size(), err, "point index out of range");
  VS_REQUIRE(depth > 0 && depth_desired > 0, err, "point depths must be positive");
  VS_TRY {
    s->points[i]->buildFrom(x, y, depth);
    s->desired_points[i]->buildFrom(xd, yd, depth_desired);
    return vs::ok(err);
  }
  VS_CATCH(err)
}

size_t vs_servo_rows(const vs_servo *s) { return s == nullptr ? 0 : 6 + 2 * s->points.size(); }

int vs_servo_compute(vs_servo *s, double qdot[6], vs_error *err) {
  VS_REQUIRE(s != nullptr && qdot != nullptr, err, "null servo or output");
  VS_REQUIRE(s->robot_set, err, "robot not set: call set_robot (cVe, eJe) first");
  VS_TRY {
    vpColVector v = s->task.computeControlLaw();
    VS_REQUIRE(v.getRows() == 6, err, "control law did not give 6 joint velocities");
    vs::from_column(v, qdot);
    s->computed = true;
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_servo_task_jacobian(const vs_servo *s, double *out, size_t capacity, vs_error *err) {
  VS_REQUIRE(s != nullptr && out != nullptr, err, "null servo or output");
  VS_REQUIRE(s->computed, err, "no control law computed yet");
  VS_TRY {
    vpMatrix J = s->task.getTaskJacobian();
    VS_REQUIRE(capacity >= J.size(), err, "output buffer smaller than the task Jacobian");
    vs::from_matrix(J, out);
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_servo_task_error(const vs_servo *s, double *out, size_t capacity, vs_error *err) {
  VS_REQUIRE(s != nullptr && out != nullptr, err, "null servo or output");
  VS_REQUIRE(s->computed, err, "no control law computed yet");
  VS_TRY {
    vpColVector e = s->task.getError();
    VS_REQUIRE(capacity >= e.getRows(), err, "output buffer smaller than the task error");
    vs::from_column(e, out);
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_servo_joint_limit_avoidance(vs_servo *s, const double q[6], const double dq[6], const double q_min[6],
                                   const double q_max[6], double rho, double rho1, double lambda_tune,
                                   double out[6], vs_error *err) {
  VS_REQUIRE(s != nullptr && q != nullptr && dq != nullptr && q_min != nullptr && q_max != nullptr &&
                 out != nullptr,
             err, "null servo, vector or output");
  VS_REQUIRE(s->computed, err, "no control law computed yet: the avoidance uses its projector");
  VS_TRY {
    vpColVector v = s->task.secondaryTaskJointLimitAvoidance(vs::to_column(q, 6), vs::to_column(dq, 6),
                                                             vs::to_column(q_min, 6), vs::to_column(q_max, 6),
                                                             rho, rho1, lambda_tune);
    VS_REQUIRE(v.getRows() == 6, err, "joint limit avoidance did not give 6 values");
    vs::from_column(v, out);
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_adaptive_gain_value(double at_zero, double at_infinity, double slope_at_zero, double norm, double *out,
                           vs_error *err) {
  VS_REQUIRE(out != nullptr, err, "null output");
  VS_TRY {
    vpAdaptiveGain gain(at_zero, at_infinity, slope_at_zero);
    *out = gain.value_const(norm);
    return vs::ok(err);
  }
  VS_CATCH(err)
}

}  // extern "C"
