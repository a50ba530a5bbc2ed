// vpDot2 blob tracking behind vs_dot.
#include "shim_common.hpp"

#include <visp3/blob/vpDot2.h>

struct vs_dot {
  vpDot2 dot;
  bool initialized = false;
  unsigned int width = 0;
  unsigned int height = 0;
};

extern "C" {

int vs_dot_new(vs_dot **out, vs_error *err) {
  VS_REQUIRE(out != nullptr, err, "output handle pointer is null");
  VS_TRY {
    auto *d = new vs_dot();
    d->dot.setGraphics(false);
    d->dot.setComputeMoments(true);
    *out = d;
    return vs::ok(err);
  }
  VS_CATCH(err)
}

void vs_dot_free(vs_dot *d) {
  try {
    delete d;
  } catch (...) {
  }
}

int vs_dot_init(vs_dot *d, const unsigned char *image, unsigned int width, unsigned int height, double u,
                double v, vs_error *err) {
  VS_REQUIRE(d != nullptr && image != nullptr, err, "null dot or image");
  VS_REQUIRE(width > 0 && height > 0, err, "image has a zero dimension");
  VS_REQUIRE(u >= 0 && v >= 0 && u < width && v < height, err, "initial pixel outside the image");
  d->initialized = false;
  VS_TRY {
    vpImage<unsigned char> I = vs::wrap_image(image, width, height);
    d->dot.initTracking(I, vpImagePoint(v, u));
    d->initialized = true;
    d->width = width;
    d->height = height;
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_dot_set_ellipsoid_shape_precision(vs_dot *d, double precision, vs_error *err) {
  VS_REQUIRE(d != nullptr, err, "null dot");
  VS_REQUIRE(precision >= 0.0 && precision <= 1.0, err, "ellipsoid shape precision outside [0, 1]");
  VS_TRY {
    d->dot.setEllipsoidShapePrecision(precision);
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_dot_track(vs_dot *d, const unsigned char *image, unsigned int width, unsigned int height, vs_error *err) {
  VS_REQUIRE(d != nullptr && image != nullptr, err, "null dot or image");
  VS_REQUIRE(d->initialized, err, "dot not initialized: call init first");
  VS_REQUIRE(width == d->width && height == d->height, err, "image size differs from the one the dot was started on");
  VS_TRY {
    vpImage<unsigned char> I = vs::wrap_image(image, width, height);
    d->dot.track(I);
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_dot_cog(const vs_dot *d, double out[2], vs_error *err) {
  VS_REQUIRE(d != nullptr && out != nullptr, err, "null dot or output");
  VS_REQUIRE(d->initialized, err, "dot not initialized");
  VS_TRY {
    vpImagePoint cog = d->dot.getCog();
    out[0] = cog.get_u();
    out[1] = cog.get_v();
    return vs::ok(err);
  }
  VS_CATCH(err)
}

int vs_dot_area(const vs_dot *d, double *out, vs_error *err) {
  VS_REQUIRE(d != nullptr && out != nullptr, err, "null dot or output");
  VS_REQUIRE(d->initialized, err, "dot not initialized");
  VS_TRY {
    *out = d->dot.getArea();
    return vs::ok(err);
  }
  VS_CATCH(err)
}

}  // extern "C"
