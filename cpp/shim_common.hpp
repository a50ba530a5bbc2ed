// Shared by every shim body: the catch-all that turns any C++ exception into a vs_error,
// and conversions between the flat C arrays of visp_shim.h and ViSP types.
#ifndef CONSTRAINED_SERVO_SHIM_COMMON_HPP
#define CONSTRAINED_SERVO_SHIM_COMMON_HPP

#include "visp_shim.h"

#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include <visp3/core/vpException.h>
#include <visp3/core/vpHomogeneousMatrix.h>
#include <visp3/core/vpImage.h>
#include <visp3/core/vpIoException.h>
#include <visp3/core/vpMatrix.h>
#include <visp3/core/vpMatrixException.h>
#include <visp3/core/vpTrackingException.h>
#include <visp3/robot/vpRobotException.h>
#include <visp3/vision/vpPoseException.h>
#include <visp3/visual_features/vpFeatureException.h>
#include <visp3/vs/vpServoException.h>

namespace vs {

inline int fail(vs_error *err, int kind, int code, const char *message) {
  if (err != nullptr) {
    err->kind = kind;
    err->code = code;
    std::snprintf(err->message, VS_MESSAGE_CAPACITY, "%s", message != nullptr ? message : "");
  }
  return kind;
}

inline int ok(vs_error *err) {
  if (err != nullptr) {
    err->kind = VS_OK;
    err->code = 0;
    err->message[0] = '\0';
  }
  return VS_OK;
}

inline int visp_fail(vs_error *err, int kind, const vpException &e) {
  return fail(err, kind, e.getCode(), e.getStringMessage().c_str());
}

// Every shim body is `VS_TRY { ... } VS_CATCH(err)`. Subclasses first: ViSP's codes overlap
// between exception classes, so only the class tells the kind.
#define VS_TRY try
#define VS_CATCH(err)                                                                                    \
  catch (const vpTrackingException &e) { return vs::visp_fail(err, VS_TRACKING, e); }                    \
  catch (const vpIoException &e) { return vs::visp_fail(err, VS_IO, e); }                                \
  catch (const vpMatrixException &e) { return vs::visp_fail(err, VS_MATRIX, e); }                        \
  catch (const vpPoseException &e) { return vs::visp_fail(err, VS_POSE, e); }                            \
  catch (const vpRobotException &e) { return vs::visp_fail(err, VS_ROBOT, e); }                          \
  catch (const vpServoException &e) { return vs::visp_fail(err, VS_SERVO, e); }                          \
  catch (const vpFeatureException &e) { return vs::visp_fail(err, VS_SERVO, e); }                        \
  catch (const vpException &e) { return vs::visp_fail(err, VS_VISP, e); }                                \
  catch (const std::exception &e) { return vs::fail(err, VS_STD, 0, e.what()); }                         \
  catch (...) { return vs::fail(err, VS_UNKNOWN, 0, "unknown C++ exception"); }

#define VS_REQUIRE(cond, err, message)                                                                   \
  do {                                                                                                   \
    if (!(cond)) return vs::fail(err, VS_INVALID, 0, message);                                           \
  } while (0)

inline vpHomogeneousMatrix to_homogeneous(const double m[16]) {
  vpHomogeneousMatrix h;
  for (unsigned int i = 0; i < 4; ++i)
    for (unsigned int j = 0; j < 4; ++j) h[i][j] = m[4 * i + j];
  return h;
}

inline void from_homogeneous(const vpHomogeneousMatrix &h, double m[16]) {
  for (unsigned int i = 0; i < 4; ++i)
    for (unsigned int j = 0; j < 4; ++j) m[4 * i + j] = h[i][j];
}

template <class M> void from_matrix(const M &a, double *out) {
  for (unsigned int i = 0; i < a.getRows(); ++i)
    for (unsigned int j = 0; j < a.getCols(); ++j) out[a.getCols() * i + j] = a[i][j];
}

template <class M> void to_matrix(const double *in, M &a) {
  for (unsigned int i = 0; i < a.getRows(); ++i)
    for (unsigned int j = 0; j < a.getCols(); ++j) a[i][j] = in[a.getCols() * i + j];
}

inline vpColVector to_column(const double *in, unsigned int n) {
  vpColVector v(n);
  for (unsigned int i = 0; i < n; ++i) v[i] = in[i];
  return v;
}

inline void from_column(const vpColVector &v, double *out) {
  for (unsigned int i = 0; i < v.getRows(); ++i) out[i] = v[i];
}

// Wraps a caller's buffer without copy; ViSP never frees it (copyData = false).
inline vpImage<unsigned char> wrap_image(const unsigned char *data, unsigned int width, unsigned int height) {
  return vpImage<unsigned char>(const_cast<unsigned char *>(data), height, width, false);
}

}  // namespace vs

#endif
