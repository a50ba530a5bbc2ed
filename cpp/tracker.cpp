// vpMbGenericTracker (edge mode, or edge + KLT) behind vs_tracker.
#include "shim_common.hpp"

#include <dlfcn.h>
#include <gsl/gsl_cblas.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <mutex>
#include <sstream>
#include <vector>

#include <visp3/core/vpCameraParameters.h>
#include <visp3/core/vpXmlParserCamera.h>
#include <visp3/io/vpImageIo.h>
#include <opencv2/core/mat.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <visp3/klt/vpKltOpencv.h>
#include <visp3/mbt/vpMbGenericTracker.h>

namespace {

// vpMbGenericTracker whose next track can skip its moving-edge search, once. A restart
// (initFromPose) searches every site on the image it is given (once without the contrast test,
// then with it); a track on that same image would search them all again from where they now
// stand, and find each where it is (the site's own position has the contrast ratio 1 that the
// search prefers), but for a site whose range holds, before it, a position of exactly its
// convolution (a flat rendered edge): the search takes the first of them, so the site steps
// along the tie. Skipping that search saves a third of the moving edges' work on a restarted
// frame; it moves a run only through such ties. With depth features beside the edges, the same
// pre-tracking step also segments the frame's point cloud: that part still runs, with the edges
// left out of the tracker's type for its length (the type is a plain field of each camera's
// tracker, read by that step).
class RestartableTracker : public vpMbGenericTracker {
public:
  using vpMbGenericTracker::vpMbGenericTracker;

  // The tracker's Sobel kernels for the projection error (vpMbTracker keeps them protected).
  const vpMatrix &sobel_x() const { return m_SobelX; }
  const vpMatrix &sobel_y() const { return m_SobelY; }

  // Set just after a restart of the edge tracker, on the image the next track gets.
  bool sites_just_searched = false;

protected:
  void preTracking(std::map<std::string, const vpImage<unsigned char> *> &images,
                   std::map<std::string, const std::vector<vpColVector> *> &point_clouds,
                   std::map<std::string, unsigned int> &widths,
                   std::map<std::string, unsigned int> &heights) override {
    if (sites_just_searched) {
      sites_just_searched = false;
      const int type = getTrackerType();
      const int without_edges = type & ~EDGE_TRACKER;
      if (without_edges == 0) return;
      setTrackerType(without_edges);
      struct Restored {
        RestartableTracker &tracker;
        int type;
        ~Restored() { tracker.setTrackerType(type); }
      } restored{*this, type};
      vpMbGenericTracker::preTracking(images, point_clouds, widths, heights);
      return;
    }
    vpMbGenericTracker::preTracking(images, point_clouds, widths, heights);
  }
};

}  // namespace

namespace {

// Clears a flag however the scope ends (a track that throws leaves no skip for the next frame).
struct ClearedOnExit {
  bool &flag;
  ~ClearedOnExit() { flag = false; }
};

}  // namespace

// The point cloud ViSP's depth trackers read: one vpColVector (X, Y, Z) a pixel, row-major.
// Each vector's own heap block lies apart from the next, so a frame's fill wrote one scattered
// cache line a pixel; here every vector's public `data` points into one contiguous buffer
// instead, which a fill writes in order. ViSP reads the points through `data` (vpColVector's
// operator[]) and never resizes them (it takes the cloud as const). Each vector gets its own
// block back before it is destroyed, so that ViSP's destructor frees what it allocated.
class PointCloud {
 public:
  PointCloud() = default;
  PointCloud(const PointCloud &) = delete;
  PointCloud &operator=(const PointCloud &) = delete;
  ~PointCloud() { give_back(); }

  size_t size() const { return points_.size(); }
  // n points at the origin.
  void reset(size_t n) {
    give_back();
    coordinates_.assign(3 * n, 0.0);
    points_.assign(n, vpColVector(3, 0.0));
    own_.resize(n);
    for (size_t k = 0; k < n; ++k) {
      own_[k] = points_[k].data;
      points_[k].data = &coordinates_[3 * k];
    }
  }
  // X, Y, Z of point k.
  double *at(size_t k) { return coordinates_.data() + 3 * k; }
  const std::vector<vpColVector> *visp() const { return &points_; }

 private:
  void give_back() {
    for (size_t k = 0; k < own_.size(); ++k) points_[k].data = own_[k];
    own_.clear();
  }
  std::vector<double> coordinates_;
  std::vector<vpColVector> points_;
  std::vector<double *> own_;
};

struct vs_tracker {
  RestartableTracker tracker{1, vpMbGenericTracker::EDGE_TRACKER};
  bool model_loaded = false;
  bool initialized = false;
  bool klt = false;
  bool covariance = false;
  unsigned int width = 0;
  unsigned int height = 0;
  // What a native tracker with the same settings needs that ViSP does not return.
  std::string model_path;
  bool lod_set = false;
  bool lod = false;
  double lod_min_line_length = 0;
  double lod_min_polygon_area = 0;
  bool distortion = false;
  // RGB-D (vs_tracker_use_depth): depth features beside the edges, and the point cloud handed
  // to them, kept between frames (allocated once).
  bool depth = false;
  PointCloud cloud;
  // The box of the cloud holding points (u0, v0, u1, v1, inclusive); empty when u0 > u1.
  unsigned int cloud_box[4] = {1, 1, 0, 0};
};

namespace {

// vpMbTracker's constructor fills its Sobel kernels through vpImageFilter::getSobelKernelX/Y,
// which write to a static array on every call: one construction at a time.
std::mutex construction_mutex;

// The tracker's SVD goes through GSL, which calls CBLAS. Netlib's reference CBLAS (libblas.so.3,
// loaded for OpenCV and LAPACK) writes two globals on every call: a data race between trackers
// on two threads. GSL's own CBLAS (libgslcblas, on ViSP's link line) keeps no state. This
// reference (retained: the linker drops unused sections, and with them the need) makes every
// program that uses the tracker need libgslcblas itself, and the loader, which searches a
// program's own libraries before theirs, then binds every cblas_* call to it.
[[gnu::used, gnu::retain]] decltype(&cblas_dgemv) const gsl_cblas_dgemv = &cblas_dgemv;

// KLT's OpenCV calls (goodFeaturesToTrack, calcOpticalFlowPyrLK) spread over OpenCV's TBB pool,
// whose lock-free hand-offs no race checker can follow, and which oversubscribes the cores a
// campaign's workers already fill. The first hybrid tracker makes OpenCV run sequentially, in
// the calling thread, for the rest of the process. It also makes, once, the first-use
// initialisations that OpenCV and TBB otherwise do lazily and unguarded from whichever threads
// come first (OpenCV's default matrix allocator, TBB's cached concurrency).
std::once_flag opencv_sequential;

// Runs a ViSP loader with its output captured; on failure the message carries what ViSP printed.
template <class Load> int load_quietly(Load load, vs_error *err) {
  std::lock_guard<std::mutex> lock(vs::capture_mutex());
  vs::CapturedStreams captured;
  try {
    load();
  } catch (const vpException &e) {
    std::string said = captured.error_text();
    std::string message = e.getStringMessage();
    if (!said.empty()) message += " (ViSP printed: " + said + ")";
    return vs::fail(err, VS_IO, e.getCode(), message.c_str());
  }
  return VS_OK;
}

int require_image(const vs_tracker *t, const unsigned char *image, unsigned int width, unsigned int height,
                  vs_error *err) {
  if (image == nullptr) return vs::fail(err, VS_INVALID, 0, "image buffer is null");
  if (width == 0 || height == 0) return vs::fail(err, VS_INVALID, 0, "image has a zero dimension");
  if (t->initialized && (width != t->width || height != t->height)) {
    char message[200];
    std::snprintf(message, sizeof message, "image is %ux%u but the tracker was initialized on %ux%u", width,
                  height, t->width, t->height);
    return vs::fail(err, VS_INVALID, 0, message);
  }
  return VS_OK;
}

}  // namespace

extern "C" {

int vs_tracker_new(vs_tracker **out, vs_error *err) {
  VS_REQUIRE(out != nullptr, err, "output handle pointer is null");
  VS_TRY {
    vs_tracker *t = nullptr;
    {
      std::lock_guard<std::mutex> lock(construction_mutex);
      t = new vs_tracker();
    }
    t->tracker.setProjectionErrorComputation(true);
    t->tracker.setDisplayFeatures(false);
    *out = t;
    return vs::ok(err);
  }
  VS_CATCH(err)
}

void vs_tracker_free(vs_tracker *t) {
  try {
    delete t;
  } catch (...) {
  }
}

int vs_tracker_load_model(vs_tracker *t, const char *path, vs_error *err) {
  VS_REQUIRE(t != nullptr && path != nullptr, err, "null tracker or path");
  VS_TRY {
    t->model_loaded = false;
    t->initialized = false;
    if (int status = load_quietly([&] { t->tracker.loadModel(path, false); }, err)) return status;
    t->model_path = path;
    t->model_loaded = true;
    t->initialized = false;
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_tracker_set_camera(vs_tracker *t, double px, double py, double u0, double v0, vs_error *err) {
  VS_REQUIRE(t != nullptr, err, "null tracker");
  VS_REQUIRE(px > 0 && py > 0, err, "focal lengths px and py must be positive");
  VS_TRY {
    t->tracker.setCameraParameters(vpCameraParameters(px, py, u0, v0));
    t->distortion = false;
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_tracker_set_camera_with_distortion(vs_tracker *t, double px, double py, double u0, double v0, double kud,
                                          double kdu, vs_error *err) {
  VS_REQUIRE(t != nullptr, err, "null tracker");
  VS_REQUIRE(px > 0 && py > 0, err, "focal lengths px and py must be positive");
  VS_REQUIRE(std::isfinite(u0) && std::isfinite(v0), err, "principal point u0, v0 must be finite");
  VS_REQUIRE(std::isfinite(kud) && std::isfinite(kdu), err, "distortion kud, kdu must be finite");
  VS_TRY {
    vpCameraParameters cam;
    cam.initPersProjWithDistortion(px, py, u0, v0, kud, kdu);
    t->tracker.setCameraParameters(cam);
    t->distortion = true;
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_tracker_camera(const vs_tracker *t, double out[4], vs_error *err) {
  VS_REQUIRE(t != nullptr && out != nullptr, err, "null tracker or output");
  VS_TRY {
    vpCameraParameters cam;
    t->tracker.getCameraParameters(cam);
    out[0] = cam.get_px();
    out[1] = cam.get_py();
    out[2] = cam.get_u0();
    out[3] = cam.get_v0();
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_tracker_set_moving_edge(vs_tracker *t, const vs_moving_edge *me, vs_error *err) {
  VS_REQUIRE(t != nullptr && me != nullptr, err, "null tracker or settings");
  VS_REQUIRE(me->mask_size >= 3 && me->mask_number >= 1 && me->range >= 1 && me->sample_step > 0, err,
             "moving-edge settings out of range (mask size >= 3, mask number >= 1, range >= 1, step > 0)");
  VS_TRY {
    vpMe m;
    m.setMaskSize(me->mask_size);
    m.setMaskNumber(me->mask_number);
    m.setRange(me->range);
    m.setThreshold(me->threshold);
    m.setMu1(me->mu1);
    m.setMu2(me->mu2);
    m.setSampleStep(me->sample_step);
    t->tracker.setMovingEdge(m);
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_tracker_moving_edge(const vs_tracker *t, vs_moving_edge *out, vs_error *err) {
  VS_REQUIRE(t != nullptr && out != nullptr, err, "null tracker or output");
  VS_TRY {
    vpMe m = t->tracker.getMovingEdge();
    out->mask_size = m.getMaskSize();
    out->mask_number = m.getMaskNumber();
    out->range = m.getRange();
    out->threshold = m.getThreshold();
    out->mu1 = m.getMu1();
    out->mu2 = m.getMu2();
    out->sample_step = m.getSampleStep();
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_tracker_init_from_pose(vs_tracker *t, const unsigned char *image, unsigned int width,
                              unsigned int height, const double c_m_o[16], vs_error *err) {
  VS_REQUIRE(t != nullptr && c_m_o != nullptr, err, "null tracker or pose");
  VS_REQUIRE(t->model_loaded, err, "no model loaded: load a .cao model before initializing");
  t->initialized = false;
  if (int status = require_image(t, image, width, height, err)) return status;
  VS_TRY {
    vpImage<unsigned char> I = vs::wrap_image(image, width, height);
    t->tracker.initFromPose(I, vs::to_homogeneous(c_m_o));
    t->initialized = true;
    t->width = width;
    t->height = height;
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_tracker_track(vs_tracker *t, const unsigned char *image, unsigned int width, unsigned int height,
                     vs_error *err) {
  VS_REQUIRE(t != nullptr, err, "null tracker");
  VS_REQUIRE(t->initialized, err, "tracker not initialized: call init_from_pose first");
  if (int status = require_image(t, image, width, height, err)) return status;
  VS_TRY {
    vpImage<unsigned char> I = vs::wrap_image(image, width, height);
    t->tracker.track(I);
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_tracker_pose(const vs_tracker *t, double c_m_o[16], vs_error *err) {
  VS_REQUIRE(t != nullptr && c_m_o != nullptr, err, "null tracker or output");
  VS_REQUIRE(t->initialized, err, "tracker not initialized: no pose yet");
  VS_TRY {
    vpHomogeneousMatrix cMo;
    t->tracker.getPose(cMo);
    vs::from_homogeneous(cMo, c_m_o);
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_tracker_projection_error(const vs_tracker *t, double *out, vs_error *err) {
  VS_REQUIRE(t != nullptr && out != nullptr, err, "null tracker or output");
  VS_TRY {
    *out = t->tracker.getProjectionError();
    return vs::ok(err);
  }
  VS_CATCH(err)
}

namespace {

// The gradient of I at (i, j) through a kernel centred on the pixel, the coordinates clamped
// into the image and truncated to whole pixels.
double kernel_response(const vpImage<unsigned char> &I, const vpMatrix &kernel, double i, double j) {
  const double offset = std::floor(kernel.getRows() / 2.0);
  const double last_row = I.getHeight() - 1.0, last_col = I.getWidth() - 1.0;
  double sum = 0;
  for (unsigned int r = 0; r < kernel.getRows(); r++) {
    const double row = std::min(std::max(i + (r - offset), 0.0), last_row);
    for (unsigned int c = 0; c < kernel.getCols(); c++) {
      const double col = std::min(std::max(j + (c - offset), 0.0), last_col);
      sum += kernel[r][c] * I(static_cast<unsigned int>(row), static_cast<unsigned int>(col));
    }
  }
  return sum;
}

}  // namespace

// The measure of vpMbEdgeTracker::computeProjectionError over the same sites (each visible,
// tracked line's moving edges but their two end sites): the mean angle between the line's
// normal and the image gradient at the site, folded into [0, 90°]. ViSP takes acos of a dot
// product of unit vectors that rounding can put past 1 (NaN for the whole frame); here its
// absolute value is clamped to 1 first. Lines only: a model with a visible cylinder or circle
// (whose sites ViSP also counts) gets NaN, judged as ViSP's own value would be.
int vs_tracker_projection_error_clamped(const vs_tracker *t, const unsigned char *image, unsigned int width,
                                        unsigned int height, double *out, vs_error *err) {
  VS_REQUIRE(t != nullptr && out != nullptr, err, "null tracker or output");
  VS_REQUIRE(t->initialized, err, "tracker not initialized: no sites yet");
  if (int status = require_image(t, image, width, height, err)) return status;
  VS_TRY {
    std::list<vpMbtDistanceCylinder *> cylinders;
    std::list<vpMbtDistanceCircle *> circles;
    t->tracker.getLcylinder(cylinders, 0);
    t->tracker.getLcircle(circles, 0);
    const auto counted = [](const auto *shape) { return shape->isVisible() && shape->isTracked(); };
    if (std::any_of(cylinders.begin(), cylinders.end(), counted) ||
        std::any_of(circles.begin(), circles.end(), counted)) {
      *out = std::numeric_limits<double>::quiet_NaN();
      return vs::ok(err);
    }
    const vpImage<unsigned char> I = vs::wrap_image(image, width, height);
    std::list<vpMbtDistanceLine *> lines;
    t->tracker.getLline(lines, 0);
    double sum = 0;
    unsigned int sites = 0;
    for (const vpMbtDistanceLine *line : lines) {
      if (!line->isVisible() || !line->isTracked()) continue;
      for (const vpMbtMeLine *me : line->meline) {
        if (me == nullptr) continue;
        const double norm = std::hypot(me->get_a(), me->get_b());
        if (!(norm > 0)) continue;
        const double na = me->get_a() / norm, nb = me->get_b() / norm;
        const std::list<vpMeSite> list = me->getMeList();
        size_t k = 0;
        for (const vpMeSite &site : list) {
          const bool end = k == 0 || k + 1 == list.size();
          k++;
          if (end) continue;
          const double gx = kernel_response(I, t->tracker.sobel_x(), site.ifloat, site.jfloat);
          const double gy = kernel_response(I, t->tracker.sobel_y(), site.ifloat, site.jfloat);
          // ViSP's gradient direction (cos, sin) of atan2(gx, gy): (gy, gx) normalised, (1, 0) when flat.
          const double g = std::hypot(gx, gy);
          const double cosine = g > 0 ? (na * gy + nb * gx) / g : na;
          sum += std::acos(std::min(std::fabs(cosine), 1.0));
          sites++;
        }
      }
    }
    *out = sites > 0 ? vpMath::deg(sum / sites) : 90.0;
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_tracker_edge_features(const vs_tracker *t, unsigned int *out, vs_error *err) {
  VS_REQUIRE(t != nullptr && out != nullptr, err, "null tracker or output");
  VS_TRY {
    *out = t->tracker.getNbFeaturesEdge();
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_tracker_model_segments(const vs_tracker *t, unsigned int width, unsigned int height,
                              const double c_m_o[16], double *segments, size_t capacity, size_t *count,
                              vs_error *err) {
  VS_REQUIRE(t != nullptr && c_m_o != nullptr && count != nullptr, err, "null tracker, pose or count");
  VS_REQUIRE(capacity == 0 || segments != nullptr, err, "null segment buffer");
  VS_REQUIRE(t->model_loaded, err, "no model loaded");
  VS_TRY {
    vpCameraParameters cam;
    t->tracker.getCameraParameters(cam);
    // getModelForDisplay is not const in ViSP 3.5 although it does not change the tracker.
    auto &tracker = const_cast<RestartableTracker &>(t->tracker);
    std::vector<std::vector<double> > model =
        tracker.getModelForDisplay(width, height, vs::to_homogeneous(c_m_o), cam, false);
    size_t n = 0;
    for (const auto &primitive : model) {
      // Lines are {0, i1, j1, i2, j2} with i the row: return (u, v) = (j, i).
      if (primitive.size() < 5 || primitive[0] != 0) continue;
      if (n < capacity) {
        segments[4 * n + 0] = primitive[2];
        segments[4 * n + 1] = primitive[1];
        segments[4 * n + 2] = primitive[4];
        segments[4 * n + 3] = primitive[3];
      }
      ++n;
    }
    *count = n;
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_tracker_set_face_angles(vs_tracker *t, int has_appear, double appear, int has_disappear, double disappear,
                               vs_error *err) {
  VS_REQUIRE(t != nullptr, err, "null tracker");
  VS_REQUIRE((!has_appear || (appear >= 0 && appear <= M_PI_2)) &&
                 (!has_disappear || (disappear >= 0 && disappear <= M_PI_2)),
             err, "face angles must be in [0, pi/2] radians");
  VS_TRY {
    if (has_appear) t->tracker.setAngleAppear(appear);
    if (has_disappear) t->tracker.setAngleDisappear(disappear);
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_tracker_set_clipping(vs_tracker *t, int has_near, double near_distance, int has_far, double far_distance,
                            int field_of_view, vs_error *err) {
  VS_REQUIRE(t != nullptr, err, "null tracker");
  VS_REQUIRE(!has_near || (std::isfinite(near_distance) && near_distance > 0), err,
             "near clipping distance must be positive");
  VS_REQUIRE(!has_far || (std::isfinite(far_distance) && far_distance > 0), err,
             "far clipping distance must be positive");
  VS_REQUIRE(!(has_near && has_far) || near_distance < far_distance, err,
             "near clipping distance must be below the far one");
  VS_TRY {
    if (has_near) t->tracker.setNearClippingDistance(near_distance);
    if (has_far) t->tracker.setFarClippingDistance(far_distance);
    unsigned int flags = t->tracker.getClipping();
    if (field_of_view)
      flags |= vpPolygon3D::FOV_CLIPPING;
    else
      flags &= ~static_cast<unsigned int>(vpPolygon3D::FOV_CLIPPING);
    t->tracker.setClipping(flags);
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_tracker_set_lod(vs_tracker *t, int use_lod, double min_line_length, double min_polygon_area,
                       vs_error *err) {
  VS_REQUIRE(t != nullptr, err, "null tracker");
  VS_REQUIRE(std::isfinite(min_line_length) && min_line_length >= 0 && std::isfinite(min_polygon_area) &&
                 min_polygon_area >= 0,
             err, "level-of-detail thresholds must be finite and non-negative");
  VS_TRY {
    t->tracker.setLod(use_lod != 0);
    t->tracker.setMinLineLengthThresh(min_line_length);
    t->tracker.setMinPolygonAreaThresh(min_polygon_area);
    t->lod_set = true;
    t->lod = use_lod != 0;
    t->lod_min_line_length = min_line_length;
    t->lod_min_polygon_area = min_polygon_area;
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_tracker_use_klt(vs_tracker *t, const vs_klt *klt, vs_error *err) {
  VS_REQUIRE(t != nullptr && klt != nullptr, err, "null tracker or KLT settings");
  VS_REQUIRE(!t->model_loaded, err, "KLT must be chosen before the model is loaded");
  VS_REQUIRE(klt->max_features >= 1 && klt->window_size >= 3 && klt->window_size % 2 == 1 &&
                 std::isfinite(klt->quality) && klt->quality > 0 && klt->quality < 1 &&
                 std::isfinite(klt->min_distance) && klt->min_distance >= 0 && std::isfinite(klt->harris) &&
                 klt->harris > 0 && klt->harris < 1 && klt->block_size >= 3 && klt->block_size % 2 == 1 &&
                 klt->pyramid_levels <= 8,
             err,
             "KLT settings out of range (max features >= 1, odd window >= 3, 0 < quality < 1, min distance >= 0, "
             "0 < harris < 1, odd block >= 3, pyramid levels <= 8)");
  VS_TRY {
    std::call_once(opencv_sequential, [] {
      cv::setNumThreads(0);
      cv::Mat::getDefaultAllocator();
      // KLT's image pyramid (cv::pyrDown) asks TBB for its concurrency, which TBB caches in a
      // global on the first query, unguarded: one small pyramid here makes that first query.
      cv::Mat pixel(8, 8, CV_8UC1, cv::Scalar(0)), half;
      cv::pyrDown(pixel, half);
    });
    t->tracker.setTrackerType(vpMbGenericTracker::EDGE_TRACKER | vpMbGenericTracker::KLT_TRACKER);
    vpKltOpencv settings;
    settings.setMaxFeatures(static_cast<int>(klt->max_features));
    settings.setWindowSize(static_cast<int>(klt->window_size));
    settings.setQuality(klt->quality);
    settings.setMinDistance(klt->min_distance);
    settings.setHarrisFreeParameter(klt->harris);
    settings.setBlockSize(static_cast<int>(klt->block_size));
    settings.setPyramidLevels(static_cast<int>(klt->pyramid_levels));
    t->tracker.setKltOpencv(settings);
    t->tracker.setKltMaskBorder(klt->mask_border);
    t->klt = true;
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_tracker_klt_points(const vs_tracker *t, unsigned int *out, vs_error *err) {
  VS_REQUIRE(t != nullptr && out != nullptr, err, "null tracker or output");
  if (!t->klt || !t->initialized) {
    *out = 0;
    return vs::ok(err);
  }
  VS_TRY {
    int n = t->tracker.getKltNbPoints();
    *out = n > 0 ? static_cast<unsigned int>(n) : 0;
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_tracker_track_from(vs_tracker *t, const unsigned char *image, unsigned int width, unsigned int height,
                          const double c_m_o[16], vs_error *err) {
  VS_REQUIRE(t != nullptr && c_m_o != nullptr, err, "null tracker or pose");
  VS_REQUIRE(t->initialized, err, "tracker not initialized: call init_from_pose first");
  if (int status = require_image(t, image, width, height, err)) return status;
  VS_TRY {
    vpImage<unsigned char> I = vs::wrap_image(image, width, height);
    const vpHomogeneousMatrix predicted = vs::to_homogeneous(c_m_o);
    if (t->klt) {
      // setPose carries the KLT points to the new pose; their search runs in the track.
      t->tracker.setPose(I, predicted);
    } else {
      t->tracker.initFromPose(I, predicted);
      t->tracker.sites_just_searched = true;
    }
    const ClearedOnExit cleared{t->tracker.sites_just_searched};
    t->tracker.track(I);
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_reference_track(const char *config, const char *camera, const char *camera_name, const char *model,
                       const char *init, int init_is_matrix, const char *const *images, unsigned int count,
                       double *poses, unsigned int *tracked, vs_error *err) {
  VS_REQUIRE(tracked != nullptr, err, "null count output");
  *tracked = 0;
  VS_REQUIRE(config != nullptr && model != nullptr && init != nullptr, err, "null file name");
  VS_REQUIRE(images != nullptr && poses != nullptr && count > 0, err, "no image or null output");
  for (unsigned int k = 0; k < count; ++k) VS_REQUIRE(images[k] != nullptr, err, "null image file name");
  VS_TRY {
    std::unique_ptr<vpMbGenericTracker> tracker;
    {
      std::lock_guard<std::mutex> lock(construction_mutex);
      tracker.reset(new vpMbGenericTracker(1, vpMbGenericTracker::EDGE_TRACKER));
    }
    if (int status = load_quietly([&] { tracker->loadConfigFile(config); }, err)) return status;
    if (int status = load_quietly([&] { tracker->loadModel(model); }, err)) return status;
    vpImage<unsigned char> I;
    vpImageIo::read(I, images[0]);
    if (camera != nullptr) {
      vpCameraParameters cam;
      vpXmlParserCamera parser;
      int parsed = vpXmlParserCamera::SEQUENCE_ERROR;
      {
        std::lock_guard<std::mutex> lock(vs::capture_mutex());
        vs::CapturedStreams captured;
        parsed = parser.parse(cam, camera, camera_name != nullptr ? camera_name : "",
                              vpCameraParameters::perspectiveProjWithDistortion, I.getWidth(), I.getHeight());
      }
      VS_REQUIRE(parsed == vpXmlParserCamera::SEQUENCE_OK, err,
                 "vpXmlParserCamera finds no perspectiveProjWithDistortion camera of that name and image size");
      tracker->setCameraParameters(cam);
    }
    if (init_is_matrix) {
      std::ifstream file(init);
      VS_REQUIRE(file.good(), err, "cannot open the initial pose file");
      vpHomogeneousMatrix c_m_o;
      c_m_o.load(file);
      tracker->initFromPose(I, c_m_o);
    } else {
      std::lock_guard<std::mutex> lock(vs::capture_mutex());
      vs::CapturedStreams captured;
      tracker->initFromPose(I, std::string(init));
    }
    for (unsigned int k = 0; k < count; ++k) {
      if (k > 0) vpImageIo::read(I, images[k]);
      tracker->track(I);
      vpHomogeneousMatrix c_m_o;
      tracker->getPose(c_m_o);
      vs::from_homogeneous(c_m_o, poses + 16 * k);
      *tracked = k + 1;
    }
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_tracker_native_replay(const vs_tracker *t, unsigned int width, unsigned int height,
                             const unsigned char *const *images, const unsigned int *calls, const double *poses,
                             unsigned int count, double *seconds, double *tracked, unsigned int *replayed,
                             vs_error *err) {
  VS_REQUIRE(replayed != nullptr, err, "null count output");
  *replayed = 0;
  VS_REQUIRE(t != nullptr && images != nullptr && calls != nullptr && poses != nullptr && seconds != nullptr &&
                 tracked != nullptr,
             err, "null tracker, images, calls, poses or output");
  VS_REQUIRE(t->model_loaded, err, "no model loaded: the native tracker loads the same model");
  VS_REQUIRE(!t->klt, err, "the native replay is of the edge tracker alone");
  VS_REQUIRE(width > 0 && height > 0, err, "image has a zero dimension");
  for (unsigned int k = 0; k < count; ++k) {
    VS_REQUIRE(images[k] != nullptr, err, "null image");
    VS_REQUIRE((calls[k] & ~static_cast<unsigned int>(VS_REPLAY_START | VS_REPLAY_RESTART | VS_REPLAY_TRACK |
                                                      VS_REPLAY_REFRESH)) == 0,
               err, "unknown replay call bits");
  }
  VS_TRY {
    std::unique_ptr<vpMbGenericTracker> native;
    {
      std::lock_guard<std::mutex> lock(construction_mutex);
      native.reset(new vpMbGenericTracker(1, vpMbGenericTracker::EDGE_TRACKER));
    }
    vpCameraParameters cam;
    t->tracker.getCameraParameters(cam);
    native->setCameraParameters(cam);
    native->setMovingEdge(t->tracker.getMovingEdge());
    native->setAngleAppear(t->tracker.getAngleAppear());
    native->setAngleDisappear(t->tracker.getAngleDisappear());
    native->setNearClippingDistance(t->tracker.getNearClippingDistance());
    native->setFarClippingDistance(t->tracker.getFarClippingDistance());
    native->setClipping(t->tracker.getClipping());
    if (t->lod_set) {
      native->setLod(t->lod);
      native->setMinLineLengthThresh(t->lod_min_line_length);
      native->setMinPolygonAreaThresh(t->lod_min_polygon_area);
    }
    native->setProjectionErrorComputation(true);
    native->setCovarianceComputation(t->covariance);
    native->setDisplayFeatures(false);
    if (int status = load_quietly([&] { native->loadModel(t->model_path, false); }, err)) return status;
    // As vs_tracker's loader: lines loaded after a camera with distortion lose it (downScale).
    if (t->distortion) native->setCameraParameters(cam);
    using Clock = std::chrono::steady_clock;
    for (unsigned int k = 0; k < count; ++k) {
      vpImage<unsigned char> I = vs::wrap_image(images[k], width, height);
      const unsigned int call = calls[k];
      const double *pose = poses + 16 * k;
      const auto start = Clock::now();
      if (call & VS_REPLAY_START) native->initFromPose(I, vs::to_homogeneous(pose));
      if (call & VS_REPLAY_RESTART) native->initFromPose(I, vs::to_homogeneous(pose + 16 * count));
      if (call & VS_REPLAY_TRACK) {
        native->track(I);
        // What a program judging its frames reads.
        vpHomogeneousMatrix c_m_o;
        native->getPose(c_m_o);
        volatile double judged = native->getProjectionError() + native->getNbFeaturesEdge() + c_m_o[2][3];
        (void)judged;
        if (call & VS_REPLAY_REFRESH) native->initFromPose(I, c_m_o);
      }
      seconds[k] = std::chrono::duration<double>(Clock::now() - start).count();
      vpHomogeneousMatrix c_m_o;
      native->getPose(c_m_o);
      vs::from_homogeneous(c_m_o, tracked + 16 * k);
      *replayed = k + 1;
    }
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_cblas_library(char *out, size_t capacity, vs_error *err) {
  VS_REQUIRE(out != nullptr && capacity > 0, err, "null or empty output buffer");
  Dl_info info{};
  if (dladdr(reinterpret_cast<void *>(gsl_cblas_dgemv), &info) == 0 || info.dli_fname == nullptr)
    return vs::fail(err, VS_INVALID, 0, "dladdr finds no library for cblas_dgemv");
  std::snprintf(out, capacity, "%s", info.dli_fname);
  return vs::ok(err);
}

}  // extern "C"

int vs_tracker_set_covariance(vs_tracker *t, int on, vs_error *err) {
  VS_REQUIRE(t != nullptr, err, "null tracker");
  VS_TRY {
    t->tracker.setCovarianceComputation(on != 0);
    t->covariance = on != 0;
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_tracker_covariance(const vs_tracker *t, double out[36], vs_error *err) {
  VS_REQUIRE(t != nullptr && out != nullptr, err, "null tracker or output");
  VS_REQUIRE(t->initialized, err, "tracker not initialized: no pose yet");
  // Checked here: ViSP 3.5 would print a warning and return an empty matrix.
  VS_REQUIRE(t->covariance, err, "covariance not computed: turn it on (setCovarianceComputation) first");
  VS_TRY {
    vpMatrix covariance = t->tracker.getCovarianceMatrix();
    VS_REQUIRE(covariance.getRows() == 6 && covariance.getCols() == 6, err,
               "no 6x6 covariance yet: track a frame with its computation on");
    for (unsigned int i = 0; i < 6; ++i)
      for (unsigned int j = 0; j < 6; ++j) out[6 * i + j] = covariance[i][j];
    return vs::ok(err);
  }
  VS_CATCH(err)
}

// The pose covariance of ViSP's trackers (vpMbTracker::computeCovarianceMatrixVVS) builds its
// diagonal weight matrix W as a dense n x n matrix, and vpMatrix::computeCovarianceMatrix
// multiplies by it (and by a dense W^2) densely: about 25 n^2 operations and three n^2
// allocations per frame for n moving edges, more than the tracking itself for a few hundred.
// This definition takes the place of ViSP's for the process (the trackers call it across
// libraries) and, when W is diagonal and the inputs finite, forms the products with W from its
// diagonal. Each entry of such a product is a sum of one product and exact zeros, so the values
// are ViSP's, and every other step is ViSP's own call on them. Otherwise ViSP's runs.
namespace {

using CovarianceVvs = vpMatrix (*)(const vpHomogeneousMatrix &, const vpColVector &, const vpMatrix &,
                                   const vpMatrix &);

const char *const covariance_vvs_symbol =
    "_ZN8vpMatrix26computeCovarianceMatrixVVSERK19vpHomogeneousMatrixRK11vpColVectorRKS_S7_";

CovarianceVvs visp_covariance_vvs() {
  static CovarianceVvs next = reinterpret_cast<CovarianceVvs>(dlsym(RTLD_NEXT, covariance_vvs_symbol));
  return next;
}

bool all_finite(const double *data, size_t size) {
  for (size_t k = 0; k < size; ++k)
    if (!std::isfinite(data[k])) return false;
  return true;
}

bool is_finite_diagonal(const vpMatrix &W) {
  if (W.getRows() != W.getCols()) return false;
  const unsigned int n = W.getRows();
  for (unsigned int i = 0; i < n; ++i) {
    const double *row = W[i];
    for (unsigned int j = 0; j < n; ++j) {
      if (i == j ? !std::isfinite(row[j]) : row[j] != 0.0) return false;
    }
  }
  return true;
}

// sigma^2 (A^T W^2 A)^+ with sigma^2 = |W b - W A x|^2 / sum(W), as vpMatrix::computeCovarianceMatrix
// with a weight matrix; W diagonal, A and b finite.
vpMatrix diagonal_weight_covariance(const vpMatrix &A, const vpColVector &x, const vpColVector &b,
                                    const vpMatrix &W) {
  const unsigned int n = W.getCols();
  const unsigned int m = A.getCols();
  double denom = 0.0;
  std::vector<double> squared(n);
  for (unsigned int i = 0; i < n; ++i) {
    denom += W[i][i];
    squared[i] = W[i][i] * W[i][i];
  }
  if (denom <= std::numeric_limits<double>::epsilon())
    throw vpMatrixException(vpMatrixException::divideByZeroError,
                            "Impossible to compute covariance matrix: not enough data");
  // Each entry as the dense product sums it: 0, plus the one product, plus exact zeros.
  vpColVector weighted_b(n);
  vpMatrix weighted_a(n, m);
  vpMatrix at_w2(m, n);
  for (unsigned int i = 0; i < n; ++i) {
    double s = 0;
    s += W[i][i] * b[i];
    weighted_b[i] = s;
    for (unsigned int j = 0; j < m; ++j) {
      double w = 0;
      w += W[i][i] * A[i][j];
      weighted_a[i][j] = w;
      double t = 0;
      t += A[i][j] * squared[i];
      at_w2[j][i] = t;
    }
  }
  double sigma2 = (weighted_b - (weighted_a * x)).t() * (weighted_b - (weighted_a * x));
  sigma2 /= denom;
  return (at_w2 * A).pseudoInverse(A.getCols() * std::numeric_limits<double>::epsilon()) * sigma2;
}

}  // namespace

vpMatrix vpMatrix::computeCovarianceMatrixVVS(const vpHomogeneousMatrix &cMo, const vpColVector &deltaS,
                                              const vpMatrix &Ls, const vpMatrix &W) {
  const bool diagonal = W.getRows() == deltaS.getRows() && Ls.getRows() == deltaS.getRows() &&
                        is_finite_diagonal(W) && all_finite(deltaS.data, deltaS.size()) &&
                        all_finite(Ls.data, Ls.size());
  if (!diagonal) {
    CovarianceVvs next = visp_covariance_vvs();
    if (next == nullptr)
      throw vpException(vpException::fatalError, "ViSP's computeCovarianceMatrixVVS is not found");
    return next(cMo, deltaS, Ls, W);
  }
  vpMatrix Js;
  vpColVector deltaP;
  vpMatrix::computeCovarianceMatrixVVS(cMo, deltaS, Ls, Js, deltaP);
  if (!all_finite(Js.data, Js.size()) || !all_finite(deltaP.data, deltaP.size())) {
    CovarianceVvs next = visp_covariance_vvs();
    if (next == nullptr)
      throw vpException(vpException::fatalError, "ViSP's computeCovarianceMatrixVVS is not found");
    return next(cMo, deltaS, Ls, W);
  }
  return diagonal_weight_covariance(Js, deltaP, deltaS, W);
}

int vs_covariance_vvs_both(const double c_m_o[16], const double *error, const double *interaction,
                           const double *weights, unsigned int rows, double ours[36], double visp[36],
                           int *replaced, vs_error *err) {
  VS_REQUIRE(c_m_o != nullptr && error != nullptr && interaction != nullptr && weights != nullptr &&
                 ours != nullptr && visp != nullptr && replaced != nullptr,
             err, "null input or output");
  // The definition the process's callers bind to is not the library's.
  *replaced = dlsym(RTLD_DEFAULT, covariance_vvs_symbol) != reinterpret_cast<void *>(visp_covariance_vvs());
  VS_REQUIRE(rows >= 6, err, "fewer than 6 rows");
  VS_TRY {
    CovarianceVvs next = visp_covariance_vvs();
    VS_REQUIRE(next != nullptr, err, "ViSP's computeCovarianceMatrixVVS is not found");
    vpColVector deltaS(rows);
    vpMatrix Ls(rows, 6);
    vpMatrix W(rows, rows);
    for (unsigned int i = 0; i < rows; ++i) {
      deltaS[i] = error[i];
      W[i][i] = weights[i];
      for (unsigned int j = 0; j < 6; ++j) Ls[i][j] = interaction[6 * i + j];
    }
    const vpHomogeneousMatrix pose = vs::to_homogeneous(c_m_o);
    const vpMatrix a = vpMatrix::computeCovarianceMatrixVVS(pose, deltaS, Ls, W);
    const vpMatrix b = next(pose, deltaS, Ls, W);
    VS_REQUIRE(a.getRows() == 6 && a.getCols() == 6 && b.getRows() == 6 && b.getCols() == 6, err,
               "a covariance is not 6x6");
    for (unsigned int i = 0; i < 6; ++i)
      for (unsigned int j = 0; j < 6; ++j) {
        ours[6 * i + j] = a[i][j];
        visp[6 * i + j] = b[i][j];
      }
    return vs::ok(err);
  }
  VS_CATCH(err)
}

// ---------------------------------------------------------------- RGB-D: depth features
// An aligned depth image beside the grey one (one camera): ViSP's depth-normal and/or dense
// depth features join the moving edges in the same pose estimation.

namespace {

// The depth image (metres along the optical axis, 0: no measure) as the point cloud ViSP's
// depth trackers read (PointCloud). Only the box `box` of the depth image holds measures: it is
// filled, and of the last frame's box only the pixels outside this one are cleared (the whole
// image costs a third of a frame's tracking).
void fill_cloud(vs_tracker *t, const float *depth, unsigned int width, unsigned int height,
                const unsigned int box[4]) {
  const size_t n = static_cast<size_t>(width) * height;
  if (t->cloud.size() != n) {
    t->cloud.reset(n);
    t->cloud_box[0] = t->cloud_box[1] = 1;
    t->cloud_box[2] = t->cloud_box[3] = 0;
  }
  const unsigned int *last = t->cloud_box;
  const bool filled = box[0] <= box[2];
  for (unsigned int i = last[1]; i <= last[3] && last[0] <= last[2]; ++i) {
    const size_t row = static_cast<size_t>(i) * width;
    if (filled && i >= box[1] && i <= box[3]) {
      // This row's filled span is written below: clear what lies either side of it.
      if (last[0] < box[0]) std::fill(t->cloud.at(row + last[0]), t->cloud.at(row + box[0]), 0.0);
      if (last[2] > box[2]) std::fill(t->cloud.at(row + box[2] + 1), t->cloud.at(row + last[2] + 1), 0.0);
    } else {
      std::fill(t->cloud.at(row + last[0]), t->cloud.at(row + last[2] + 1), 0.0);
    }
  }
  for (int k = 0; k < 4; ++k) t->cloud_box[k] = box[k];
  if (!filled) return;
  vpCameraParameters cam;
  t->tracker.getCameraParameters(cam);
  const double px = cam.get_px(), py = cam.get_py(), u0 = cam.get_u0(), v0 = cam.get_v0();
  std::vector<double> x(box[2] - box[0] + 1);
  for (unsigned int j = box[0]; j <= box[2]; ++j) x[j - box[0]] = (j - u0) / px;
  for (unsigned int i = box[1]; i <= box[3]; ++i) {
    const double y = (i - v0) / py;
    const size_t row = static_cast<size_t>(i) * width;
    double *point = t->cloud.at(row + box[0]);
    for (unsigned int j = box[0]; j <= box[2]; ++j, point += 3) {
      const double z = depth[row + j];
      point[0] = x[j - box[0]] * z;
      point[1] = y * z;
      point[2] = z;
    }
  }
}

int require_depth(const vs_tracker *t, const float *depth, unsigned int width, unsigned int height,
                  const unsigned int box[4], vs_error *err) {
  if (!t->depth) return vs::fail(err, VS_INVALID, 0, "no depth features: call vs_tracker_use_depth first");
  if (depth == nullptr || box == nullptr) return vs::fail(err, VS_INVALID, 0, "depth buffer or box is null");
  if (box[0] <= box[2] && (box[2] >= width || box[3] >= height || box[1] > box[3]))
    return vs::fail(err, VS_INVALID, 0, "depth box is not inside the image");
  return VS_OK;
}

void track_with_cloud(vs_tracker *t, const vpImage<unsigned char> &I, unsigned int width, unsigned int height) {
  const std::string name = t->tracker.getReferenceCameraName();
  std::map<std::string, const vpImage<unsigned char> *> images{{name, &I}};
  std::map<std::string, const std::vector<vpColVector> *> clouds{{name, t->cloud.visp()}};
  std::map<std::string, unsigned int> widths{{name, width}}, heights{{name, height}};
  t->tracker.track(images, clouds, widths, heights);
}

}  // namespace

extern "C" {

int vs_tracker_use_depth(vs_tracker *t, const vs_depth *depth, vs_error *err) {
  VS_REQUIRE(t != nullptr && depth != nullptr, err, "null tracker or depth settings");
  VS_REQUIRE(!t->model_loaded, err, "depth features must be chosen before the model is loaded");
  VS_REQUIRE(!t->klt, err, "depth features and KLT are not combined here");
  VS_REQUIRE(depth->normal || depth->dense, err, "choose depth-normal or dense depth features (or both)");
  VS_REQUIRE(depth->normal_step >= 1 && depth->dense_step >= 1, err, "depth sampling steps must be >= 1 pixel");
  VS_REQUIRE(depth->normal_method == 0 || depth->normal_method == 1, err,
             "depth-normal estimation method must be 0 (robust feature) or 1 (robust SVD plane)");
  VS_REQUIRE(std::isfinite(depth->edge_factor) && depth->edge_factor >= 0 && std::isfinite(depth->normal_factor) &&
                 depth->normal_factor >= 0 && std::isfinite(depth->dense_factor) && depth->dense_factor >= 0,
             err, "feature factors must be finite and non-negative");
  VS_REQUIRE(std::isfinite(depth->good_edge_ratio) && depth->good_edge_ratio >= 0 && depth->good_edge_ratio <= 1, err,
             "good moving-edge ratio must be in [0, 1]");
  VS_TRY {
    int type = vpMbGenericTracker::EDGE_TRACKER;
    if (depth->normal) type |= vpMbGenericTracker::DEPTH_NORMAL_TRACKER;
    if (depth->dense) type |= vpMbGenericTracker::DEPTH_DENSE_TRACKER;
    t->tracker.setTrackerType(type);
    if (depth->normal) {
      t->tracker.setDepthNormalFeatureEstimationMethod(
          static_cast<vpMbtFaceDepthNormal::vpFeatureEstimationType>(depth->normal_method));
      t->tracker.setDepthNormalSamplingStep(depth->normal_step, depth->normal_step);
    }
    if (depth->dense) t->tracker.setDepthDenseSamplingStep(depth->dense_step, depth->dense_step);
    std::map<vpMbGenericTracker::vpTrackerType, double> factors{
        {vpMbGenericTracker::EDGE_TRACKER, depth->edge_factor},
        {vpMbGenericTracker::DEPTH_NORMAL_TRACKER, depth->normal_factor},
        {vpMbGenericTracker::DEPTH_DENSE_TRACKER, depth->dense_factor}};
    t->tracker.setFeatureFactors(factors);
    t->tracker.setGoodMovingEdgesRatioThreshold(depth->good_edge_ratio);
    t->depth = true;
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_tracker_track_depth(vs_tracker *t, const unsigned char *image, const float *depth, unsigned int width,
                           unsigned int height, const unsigned int box[4], vs_error *err) {
  VS_REQUIRE(t != nullptr, err, "null tracker");
  VS_REQUIRE(t->initialized, err, "tracker not initialized: call init_from_pose first");
  if (int status = require_image(t, image, width, height, err)) return status;
  if (int status = require_depth(t, depth, width, height, box, err)) return status;
  VS_TRY {
    vpImage<unsigned char> I = vs::wrap_image(image, width, height);
    fill_cloud(t, depth, width, height, box);
    track_with_cloud(t, I, width, height);
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_tracker_track_depth_from(vs_tracker *t, const unsigned char *image, const float *depth, unsigned int width,
                                unsigned int height, const unsigned int box[4], const double c_m_o[16], vs_error *err) {
  VS_REQUIRE(t != nullptr && c_m_o != nullptr, err, "null tracker or pose");
  VS_REQUIRE(t->initialized, err, "tracker not initialized: call init_from_pose first");
  if (int status = require_image(t, image, width, height, err)) return status;
  if (int status = require_depth(t, depth, width, height, box, err)) return status;
  VS_TRY {
    vpImage<unsigned char> I = vs::wrap_image(image, width, height);
    t->tracker.initFromPose(I, vs::to_homogeneous(c_m_o));
    t->tracker.sites_just_searched = true;
    const ClearedOnExit cleared{t->tracker.sites_just_searched};
    fill_cloud(t, depth, width, height, box);
    track_with_cloud(t, I, width, height);
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_tracker_depth_features(const vs_tracker *t, unsigned int out[2], vs_error *err) {
  VS_REQUIRE(t != nullptr && out != nullptr, err, "null tracker or output");
  VS_TRY {
    out[0] = t->depth ? t->tracker.getNbFeaturesDepthNormal() : 0;
    out[1] = t->depth ? t->tracker.getNbFeaturesDepthDense() : 0;
    return vs::ok(err);
  }
  VS_CATCH(err)
}

}  // extern "C"
