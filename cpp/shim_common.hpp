// Shared by every shim body: the catch-all that turns any C++ exception into a vs_error,
// and conversions between the flat C arrays of visp_shim.h and ViSP types.
#ifndef CONSTRAINED_SERVO_SHIM_COMMON_HPP
#define CONSTRAINED_SERVO_SHIM_COMMON_HPP

#include "visp_shim.h"

#include <cstdio>
#include <cstring>
#include <exception>
#include <iostream>
#include <mutex>
#include <sstream>
#include <string>

#include <gsl/gsl_errno.h>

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

// GSL, ViSP 3.5's LAPACK on Debian (vpMatrix::svd, LU, QR, Cholesky go through it), calls
// abort() on a numerical failure by default (an SVD that does not converge). Its handler is
// replaced, once, by one that records the failure for the calling thread and returns: GSL's
// function then returns its error code, and the shim call that led there fails with the message.
struct NumericFailure {
  bool set = false;
  char message[VS_MESSAGE_CAPACITY] = {};
};

inline NumericFailure &numeric_failure() {
  thread_local NumericFailure failure;
  return failure;
}

inline void record_gsl_failure(const char *reason, const char *file, int line, int gsl_errno) {
  NumericFailure &failure = numeric_failure();
  if (failure.set) return;  // the first failure is the cause
  failure.set = true;
  std::snprintf(failure.message, VS_MESSAGE_CAPACITY, "GSL (ViSP's linear algebra): %s (%s:%d, gsl_errno %d)",
                reason != nullptr ? reason : "", file != nullptr ? file : "", line, gsl_errno);
}

// Called by VS_TRY before every shim body.
inline void begin_call() {
  static const bool installed = (gsl_set_error_handler(&record_gsl_failure), true);
  (void)installed;
  numeric_failure().set = false;
}

inline int fail(vs_error *err, int kind, int code, const char *message) {
  numeric_failure().set = false;
  if (err != nullptr) {
    err->kind = kind;
    err->code = code;
    std::snprintf(err->message, VS_MESSAGE_CAPACITY, "%s", message != nullptr ? message : "");
  }
  return kind;
}

inline int ok(vs_error *err) {
  NumericFailure &failure = numeric_failure();
  if (failure.set) {
    failure.set = false;
    return fail(err, VS_MATRIX, 0, failure.message);
  }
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
// between exception classes, so only the class tells the kind. A GSL failure recorded during
// the body turns its `vs::ok` into a VS_MATRIX failure (see begin_call).
#define VS_TRY                                                                                           \
  vs::begin_call();                                                                                      \
  try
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

// ViSP prints through std::cout even with verbose off (while it parses a .cao; "No solution..."
// from vpAfma6's inverse kinematics, where no solution is a result, not an error), and on a
// malformed file prints the real cause to std::cerr before rethrowing a bare "cannot read
// line". Both iostreams are pointed at buffers of this object for its lifetime and restored by
// its destructor, whatever leaves the scope. The process's descriptors are never touched: other
// threads' output (Rust writes to the descriptors, not to std::cout) goes where it always goes.
// Hold capture_mutex() for its lifetime.
class CapturedStreams {
public:
  CapturedStreams() : saved_out_(std::cout.rdbuf(out_.rdbuf())), saved_err_(std::cerr.rdbuf(err_.rdbuf())) {}
  ~CapturedStreams() {
    std::cout.rdbuf(saved_out_);
    std::cerr.rdbuf(saved_err_);
  }
  CapturedStreams(const CapturedStreams &) = delete;
  CapturedStreams &operator=(const CapturedStreams &) = delete;

  // What was written to std::cerr so far, on one line.
  std::string error_text() const {
    std::string text = err_.str();
    for (char &c : text)
      if (c == '\n' || c == '\r') c = ' ';
    return text;
  }

private:
  std::ostringstream out_;
  std::ostringstream err_;
  std::streambuf *saved_out_;
  std::streambuf *saved_err_;
};

// std::cout and std::cerr belong to the process: one capture at a time, whatever the threads.
inline std::mutex &capture_mutex() {
  static std::mutex mutex;
  return mutex;
}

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
