/*
 * C interface over the parts of ViSP 3.5 that constrained-servo uses.
 *
 * Conventions (the same for every function):
 *  - Handles are opaque (vs_tracker, vs_servo, ...). vs_X_new creates one, vs_X_free
 *    destroys it; vs_X_free(NULL) is a no-op. A handle is used by one thread at a time.
 *  - Every fallible function returns 0 on success and a non-zero vs_kind on failure, and
 *    then fills *err (which may be NULL) with the kind, ViSP's exception code and message.
 *    No C++ exception ever leaves this interface.
 *  - Homogeneous matrices are 16 doubles, row-major (ViSP's aMb: pose of b in a).
 *    Matrices are row-major; their sizes are given in the function's comment.
 *  - Images are caller-owned 8-bit grayscale buffers, row-major, width*height bytes,
 *    wrapped without copy for the duration of the call.
 */
#ifndef CONSTRAINED_SERVO_VISP_SHIM_H
#define CONSTRAINED_SERVO_VISP_SHIM_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* What kind of failure a function reports. */
typedef enum vs_kind {
  VS_OK = 0,
  VS_VISP = 1,          /* vpException not covered below */
  VS_TRACKING = 2,      /* vpTrackingException */
  VS_IO = 3,            /* vpIoException */
  VS_MATRIX = 4,        /* vpMatrixException */
  VS_POSE = 5,          /* vpPoseException */
  VS_ROBOT = 6,         /* vpRobotException */
  VS_SERVO = 7,         /* vpServoException or vpFeatureException */
  VS_STD = 8,           /* std::exception */
  VS_UNKNOWN = 9,       /* anything else */
  VS_INVALID = 10       /* rejected by the shim itself (bad size, wrong state) */
} vs_kind;

#define VS_MESSAGE_CAPACITY 1024

typedef struct vs_error {
  int kind;    /* a vs_kind */
  int code;    /* the ViSP exception code, 0 when none */
  char message[VS_MESSAGE_CAPACITY];
} vs_error;

/* ---------------------------------------------------------------- tracker
 * vpMbGenericTracker in edge mode (or edge + KLT, vs_tracker_use_klt), projection-error
 * computation on. */
typedef struct vs_tracker vs_tracker;

/* Moving-edge (vpMe) settings, as in a ViSP tracker XML <ecm> block. */
typedef struct vs_moving_edge {
  unsigned int mask_size;
  unsigned int mask_number;
  unsigned int range;
  double threshold;
  double mu1;
  double mu2;
  double sample_step;
} vs_moving_edge;

/* Creations are serialised (vpMbTracker's constructor writes a static of ViSP's). */
int vs_tracker_new(vs_tracker **out, vs_error *err);
void vs_tracker_free(vs_tracker *t);
int vs_tracker_load_model(vs_tracker *t, const char *path, vs_error *err);
int vs_tracker_set_camera(vs_tracker *t, double px, double py, double u0, double v0, vs_error *err);
/* The camera with ViSP's radial distortion (vpCameraParameters::initPersProjWithDistortion):
 * kud from normalized coordinates to pixels, kdu back. */
int vs_tracker_set_camera_with_distortion(vs_tracker *t, double px, double py, double u0, double v0, double kud,
                                          double kdu, vs_error *err);
/* out: px, py, u0, v0 */
int vs_tracker_camera(const vs_tracker *t, double out[4], vs_error *err);
int vs_tracker_set_moving_edge(vs_tracker *t, const vs_moving_edge *me, vs_error *err);
int vs_tracker_moving_edge(const vs_tracker *t, vs_moving_edge *out, vs_error *err);
int vs_tracker_init_from_pose(vs_tracker *t, const unsigned char *image, unsigned int width,
                              unsigned int height, const double c_m_o[16], vs_error *err);
int vs_tracker_track(vs_tracker *t, const unsigned char *image, unsigned int width, unsigned int height,
                     vs_error *err);
int vs_tracker_pose(const vs_tracker *t, double c_m_o[16], vs_error *err);
/* Mean angle (degrees) between the model edges and the image gradient. */
int vs_tracker_projection_error(const vs_tracker *t, double *out, vs_error *err);
/* The same measure over the same sites, on the image the last track got, with each site's
 * cosine clamped to 1: ViSP 3.5's is NaN when rounding puts one past it. */
int vs_tracker_projection_error_clamped(const vs_tracker *t, const unsigned char *image, unsigned int width,
                                        unsigned int height, double *out, vs_error *err);
int vs_tracker_edge_features(const vs_tracker *t, unsigned int *out, vs_error *err);
/* Visible model segments at c_m_o, 4 doubles each (u1, v1, u2, v2 in pixels).
 * Writes at most capacity segments and the total count to *count. */
int vs_tracker_model_segments(const vs_tracker *t, unsigned int width, unsigned int height,
                              const double c_m_o[16], double *segments, size_t capacity, size_t *count,
                              vs_error *err);
/* Faces appear below `appear` and disappear past `disappear` (radians, angle to the normal),
 * each set only when its has_ flag is non-zero. */
int vs_tracker_set_face_angles(vs_tracker *t, int has_appear, double appear, int has_disappear, double disappear,
                               vs_error *err);
/* Near and far clipping distances (metres), each set only when its has_ flag is non-zero;
 * field_of_view non-zero adds FOV clipping, zero removes it. */
int vs_tracker_set_clipping(vs_tracker *t, int has_near, double near_distance, int has_far, double far_distance,
                            int field_of_view, vs_error *err);
/* Level of detail of the faces loaded: min line length (pixels) and min polygon area (pixels^2). */
int vs_tracker_set_lod(vs_tracker *t, int use_lod, double min_line_length, double min_polygon_area,
                       vs_error *err);

/* KLT (vpKltOpencv) settings, as in a ViSP tracker XML <klt> block. */
typedef struct vs_klt {
  unsigned int max_features;
  unsigned int window_size;
  double quality;
  double min_distance;
  double harris;
  unsigned int block_size;
  unsigned int pyramid_levels;
  unsigned int mask_border;
} vs_klt;

/* Makes the tracker ViSP's edge + KLT hybrid (EDGE_TRACKER | KLT_TRACKER) with these KLT
 * settings; before a model is loaded (the faces are split between the trackers at load). */
int vs_tracker_use_klt(vs_tracker *t, const vs_klt *klt, vs_error *err);
/* KLT points the last frame's pose rests on (0 without KLT). */
int vs_tracker_klt_points(const vs_tracker *t, unsigned int *out, vs_error *err);
/* Tracks an image from a predicted pose: the moving edges restart on it where the model
 * projects at c_m_o (initFromPose), then the track, without searching again the sites the
 * restart has just searched. With KLT (vpMbGenericTracker::setPose) the KLT points are carried
 * to where the new pose puts them, keeping their history, and the track searches both. */
int vs_tracker_track_from(vs_tracker *t, const unsigned char *image, unsigned int width, unsigned int height,
                          const double c_m_o[16], vs_error *err);

/* Computes the covariance of each pose from now on (vpMbTracker::setCovarianceComputation). */
/* ViSP's own edge tracker (vpMbGenericTracker, EDGE_TRACKER) set up by ViSP's loaders alone:
 * loadConfigFile(config), loadModel(model), the first image read by vpImageIo::read and the
 * tracker started on it from `init` (a .pos file through initFromPose when init_is_matrix is 0,
 * else a 4x4 vpHomogeneousMatrix text file through vpHomogeneousMatrix::load); then every image,
 * the first included, tracked in turn, its cMo written to poses[16 k .. 16 k + 15] and *tracked
 * set to k + 1; a failure stops there (*tracked then counts the images tracked before it). When
 * `camera` is not null, the camera named `camera_name` ("" or null: a camera without a name) is
 * read from that vpXmlParserCamera file, model perspectiveProjWithDistortion at the first image's
 * size, and set after the configuration's. The reference the project's tracking is tested
 * against. */
int vs_reference_track(const char *config, const char *camera, const char *camera_name, const char *model,
                       const char *init, int init_is_matrix, const char *const *images, unsigned int count,
                       double *poses, unsigned int *tracked, vs_error *err);

int vs_tracker_set_covariance(vs_tracker *t, int on, vs_error *err);

/* What a frame of vs_tracker_native_replay calls, as bits. */
#define VS_REPLAY_START 1u   /* initFromPose at the frame's pose, before anything else */
#define VS_REPLAY_RESTART 2u /* initFromPose at the frame's restart pose (a prediction) */
#define VS_REPLAY_TRACK 4u   /* track, then read the pose, the projection error, the edge count */
#define VS_REPLAY_REFRESH 8u /* after the track, initFromPose at the pose it found */

/* A native ViSP program beside t: a plain vpMbGenericTracker (EDGE_TRACKER) with t's settings
 * (camera, moving edges, face angles, clipping, level of detail, covariance; projection error
 * on) and t's model, makes on images[k] (width x height) the calls calls[k] says, with the
 * frame's pose at poses[16 k] (row-major cMo) and its restart pose at poses[16 (count + k)];
 * seconds[k] is the wall time of frame k's calls, tracked[16 k] the tracker's cMo after them. A
 * ViSP failure stops the replay, *replayed counting the frames done before it. */
int vs_tracker_native_replay(const vs_tracker *t, unsigned int width, unsigned int height,
                             const unsigned char *const *images, const unsigned int *calls, const double *poses,
                             unsigned int count, double *seconds, double *tracked, unsigned int *replayed,
                             vs_error *err);
/* The last pose's covariance (ViSP's, row-major 6x6 over the parameters of cMo: translation,
 * then theta-u, as vpPoseVector orders them), once a frame has been tracked with it on. */
int vs_tracker_covariance(const vs_tracker *t, double out[36], vs_error *err);

/* vpMatrix::computeCovarianceMatrixVVS(cMo, error, L, diag(weights)) for `rows` rows (L
 * row-major rows x 6) twice: through the process's definition (the shim's, which forms the
 * products with the diagonal weights from the diagonal) into ours, and through ViSP's own
 * (libvisp_core's) into visp; row-major 6x6. *replaced says whether the process's callers
 * bind to the shim's definition. */
int vs_covariance_vvs_both(const double c_m_o[16], const double *error, const double *interaction,
                           const double *weights, unsigned int rows, double ours[36], double visp[36],
                           int *replaced, vs_error *err);

/* RGB-D: depth features beside the edges (EDGE_TRACKER | DEPTH_NORMAL_TRACKER and/or
 * DEPTH_DENSE_TRACKER), one camera whose depth image is aligned with its grey image. */
typedef struct vs_depth {
  int normal;                /* depth-normal features: one plane a face */
  int dense;                 /* dense depth: point-to-plane distances */
  unsigned int normal_step;  /* sampling step of each, pixels */
  unsigned int dense_step;
  int normal_method;         /* vpMbtFaceDepthNormal: 0 robust feature, 1 robust SVD plane */
  double edge_factor;        /* vpMbGenericTracker::setFeatureFactors */
  double normal_factor;
  double dense_factor;
  /* vpMbEdgeTracker's least share of good moving edges before track() throws (ViSP: 0.4) */
  double good_edge_ratio;
} vs_depth;

/* Before a model is loaded, and not with KLT. */
int vs_tracker_use_depth(vs_tracker *t, const vs_depth *depth, vs_error *err);
/* Tracks the grey image with the depth image beside it: width*height floats, metres along the
 * optical axis, 0 where nothing is measured (the caller checks they are finite and >= 0), all
 * measures inside box (u0, v0, u1, v1, pixels, inclusive; u0 > u1: none). */
int vs_tracker_track_depth(vs_tracker *t, const unsigned char *image, const float *depth, unsigned int width,
                           unsigned int height, const unsigned int box[4], vs_error *err);
/* The same from a predicted pose (the moving edges restart there first, as vs_tracker_track_from). */
int vs_tracker_track_depth_from(vs_tracker *t, const unsigned char *image, const float *depth, unsigned int width,
                                unsigned int height, const unsigned int box[4], const double c_m_o[16],
                                vs_error *err);
/* out: depth-normal and dense depth features of the last frame. */
int vs_tracker_depth_features(const vs_tracker *t, unsigned int out[2], vs_error *err);

/* ---------------------------------------------------------------- pose
 * vpPose from n 2D-3D pairs: points (n*3, object frame, metres), image (n*2, normalized
 * coordinates x = X/Z, y = Y/Z). DEMENTHON and LAGRANGE are tried, the one with the
 * smaller residual is refined with VIRTUAL_VS. */
int vs_pose_compute(const double *points, const double *image, size_t n, double c_m_o[16],
                    double *residual, vs_error *err);
/* The same pairs refined with VIRTUAL_VS alone from the guess c_m_o (in and out): a pose
 * tracked from one frame to the next, where the last pose is already close. */
int vs_pose_refine(const double *points, const double *image, size_t n, double c_m_o[16], double *residual,
                   vs_error *err);

/* ---------------------------------------------------------------- servo
 * vpServo, eye-in-hand, joint-space form (EYEINHAND_L_cVe_eJe), with
 * vpFeatureTranslation(cdMc) + vpFeatureThetaU(cdRc) and a stack of vpFeaturePoint. */
typedef struct vs_servo vs_servo;

typedef enum vs_interaction {
  VS_INTERACTION_CURRENT = 0,
  VS_INTERACTION_DESIRED = 1,
  VS_INTERACTION_MEAN = 2
} vs_interaction;

int vs_servo_new_pbvs(vs_servo **out, int interaction, size_t points, vs_error *err);
void vs_servo_free(vs_servo *s);
int vs_servo_set_constant_gain(vs_servo *s, double lambda, vs_error *err);
int vs_servo_set_adaptive_gain(vs_servo *s, double at_zero, double at_infinity, double slope_at_zero,
                               vs_error *err);
/* c_v_e: 6x6 velocity twist from effector to camera; e_j_e: 6x6 robot Jacobian. */
int vs_servo_set_robot(vs_servo *s, const double c_v_e[36], const double e_j_e[36], vs_error *err);
int vs_servo_set_pbvs(vs_servo *s, const double cd_m_c[16], vs_error *err);
/* Current (x, y, Z) and desired (xd, yd, Zd) of point i, normalized coordinates. */
int vs_servo_set_point(vs_servo *s, size_t i, double x, double y, double depth, double xd, double yd,
                       double depth_desired, vs_error *err);
/* Rows of the task: 6 + 2*points. */
size_t vs_servo_rows(const vs_servo *s);
/* qdot: 6 joint velocities. */
int vs_servo_compute(vs_servo *s, double qdot[6], vs_error *err);
/* After compute: the task Jacobian (rows x 6) and error (rows). */
int vs_servo_task_jacobian(const vs_servo *s, double *out, size_t capacity, vs_error *err);
int vs_servo_task_error(const vs_servo *s, double *out, size_t capacity, vs_error *err);
/* vpServo::secondaryTaskJointLimitAvoidance after compute: out 6 joint velocities. */
int vs_servo_joint_limit_avoidance(vs_servo *s, const double q[6], const double dq[6], const double q_min[6],
                                   const double q_max[6], double rho, double rho1, double lambda_tune,
                                   double out[6], vs_error *err);

/* vpAdaptiveGain(at_zero, at_infinity, slope_at_zero).value(norm) */
int vs_adaptive_gain_value(double at_zero, double at_infinity, double slope_at_zero, double norm, double *out,
                           vs_error *err);

/* ---------------------------------------------------------------- Afma6
 * vpAfma6 kinematic model (Inria 6-DOF gantry), default tool. */
typedef struct vs_afma6 vs_afma6;

int vs_afma6_new(vs_afma6 **out, vs_error *err);
void vs_afma6_free(vs_afma6 *r);
int vs_afma6_f_m_c(const vs_afma6 *r, const double q[6], double f_m_c[16], vs_error *err);
int vs_afma6_f_m_e(const vs_afma6 *r, const double q[6], double f_m_e[16], vs_error *err);
int vs_afma6_e_m_c(const vs_afma6 *r, double e_m_c[16], vs_error *err);
int vs_afma6_e_j_e(const vs_afma6 *r, const double q[6], double e_j_e[36], vs_error *err);
int vs_afma6_c_v_e(const vs_afma6 *r, double c_v_e[36], vs_error *err);
int vs_afma6_joint_limits(const vs_afma6 *r, double q_min[6], double q_max[6], vs_error *err);
/* q: initial guess in, nearest solution out; *solutions: how many ViSP found (0: none). */
int vs_afma6_inverse(const vs_afma6 *r, const double f_m_c[16], double q[6], int *solutions, vs_error *err);

/* ---------------------------------------------------------------- QP
 * vpQuadProg::solveQPi: min |Q x - r|^2 s.t. C x <= d. Q: rows x n, C: constraints x n.
 * *feasible is 0 when ViSP found no solution. */
int vs_quadprog_solve_qpi(const double *q_matrix, const double *r, size_t rows, size_t n, const double *c_matrix,
                          const double *d, size_t constraints, double *x, int *feasible, vs_error *err);

/* The file of the library that cblas_dgemv is bound to in this process (GSL's CBLAS, which keeps
 * no state, when the tracker's link took effect), NUL-terminated, truncated to capacity. */
int vs_cblas_library(char *out, size_t capacity, vs_error *err);

/* ---------------------------------------------------------------- hand-offs
 * Happens-before annotations for helgrind and DRD (no-ops natively and without valgrind's
 * header): everything a thread did before vs_handoff_before(token) is seen by a thread after its
 * vs_handoff_after(token), as a channel between them guarantees. */
void vs_handoff_before(const void *token);
void vs_handoff_after(const void *token);

/* ---------------------------------------------------------------- dots
 * vpDot2 blob tracking. */
typedef struct vs_dot vs_dot;

int vs_dot_new(vs_dot **out, vs_error *err);
void vs_dot_free(vs_dot *d);
int vs_dot_init(vs_dot *d, const unsigned char *image, unsigned int width, unsigned int height, double u,
                double v, vs_error *err);
/* precision in [0, 1]: how ellipse-like the blob must be (vpDot2's default 0.65; 0 disables the test). */
int vs_dot_set_ellipsoid_shape_precision(vs_dot *d, double precision, vs_error *err);
int vs_dot_track(vs_dot *d, const unsigned char *image, unsigned int width, unsigned int height, vs_error *err);
/* out: centre of gravity u, v (pixels) */
int vs_dot_cog(const vs_dot *d, double out[2], vs_error *err);
int vs_dot_area(const vs_dot *d, double *out, vs_error *err);

#ifdef __cplusplus
}
#endif

#endif
