//! `vpQuadProg`, `vpDot2` and the AprilTag detector through their wrappers.

use constrained_servo::image::GrayImage;
use constrained_servo::visp::{solve_qpi, DetectorSettings, Dot2, ErrorKind, TagDetector};
use nalgebra::{DMatrix, DVector};

#[test]
fn qp_projects_onto_a_half_plane() {
    // min |x − (2, 1)|² s.t. x0 + x1 ≤ 1 → x = (1, 0).
    let q = DMatrix::identity(2, 2);
    let r = DVector::from_vec(vec![2.0, 1.0]);
    let c = DMatrix::from_row_slice(1, 2, &[1.0, 1.0]);
    let d = DVector::from_vec(vec![1.0]);
    let x = solve_qpi(&q, &r, &c, &d).expect("QP").expect("feasible");
    assert!((x[0] - 1.0).abs() < 1e-9 && x[1].abs() < 1e-9, "{x}");
    // An inactive constraint leaves the unconstrained solution.
    let d = DVector::from_vec(vec![10.0]);
    let x = solve_qpi(&q, &r, &c, &d).expect("QP").expect("feasible");
    assert!((x[0] - 2.0).abs() < 1e-9 && (x[1] - 1.0).abs() < 1e-9, "{x}");
}

#[test]
fn qp_rejects_mismatched_sizes() {
    let err = solve_qpi(&DMatrix::identity(2, 2), &DVector::zeros(3), &DMatrix::zeros(0, 2), &DVector::zeros(0))
        .expect_err("sizes");
    assert_eq!(err.kind, ErrorKind::InvalidArgument);
}

fn disc_image(cu: f64, cv: f64, radius: f64) -> GrayImage {
    let (w, h) = (320u32, 240u32);
    let mut pixels = vec![230u8; (w * h) as usize];
    for v in 0..h {
        for u in 0..w {
            let (du, dv) = (u as f64 - cu, v as f64 - cv);
            if du * du + dv * dv <= radius * radius {
                pixels[(v * w + u) as usize] = 20;
            }
        }
    }
    GrayImage::from_pixels(w, h, pixels).expect("image")
}

#[test]
fn dot_is_found_and_followed() {
    let mut dot = Dot2::new().expect("dot");
    assert!(dot.cog().is_err(), "no centre before init");
    dot.init(&disc_image(100.0, 80.0, 8.0), 100.0, 80.0).expect("init");
    let (u, v) = dot.cog().expect("cog");
    assert!((u - 100.0).abs() < 0.05 && (v - 80.0).abs() < 0.05, "({u}, {v})");
    let area = dot.area().expect("area");
    // vpDot2 counts the pixels strictly inside the border it follows: a little under πr².
    let disc = std::f64::consts::PI * 64.0;
    assert!(area > 0.8 * disc && area < 1.05 * disc, "area {area}");
    dot.track(&disc_image(103.0, 82.0, 8.0)).expect("track");
    let (u, v) = dot.cog().expect("cog");
    assert!((u - 103.0).abs() < 0.05 && (v - 82.0).abs() < 0.05, "({u}, {v})");
}

#[test]
fn dot_on_a_blank_image_is_an_error() {
    let mut dot = Dot2::new().expect("dot");
    dot.init(&disc_image(100.0, 80.0, 8.0), 100.0, 80.0).expect("init");
    assert!(dot.track(&GrayImage::filled(320, 240, 230)).is_err());
    assert!(Dot2::new().expect("dot").init(&GrayImage::filled(10, 10, 0), 50.0, 5.0).is_err());
}

#[test]
fn dot_refuses_a_pixel_outside_and_an_image_of_another_size() {
    let mut dot = Dot2::new().expect("dot");
    let err = dot.track(&disc_image(100.0, 80.0, 8.0)).expect_err("not started");
    assert_eq!(err.kind, ErrorKind::InvalidArgument, "{err}");
    let err = dot.init(&disc_image(100.0, 80.0, 8.0), f64::NAN, 80.0).expect_err("NaN pixel");
    assert!(err.message.contains("outside the 320x240 image"), "{err}");
    dot.init(&disc_image(100.0, 80.0, 8.0), 100.0, 80.0).expect("init");
    let err = dot.track(&GrayImage::filled(160, 120, 230)).expect_err("smaller image");
    assert_eq!(err.kind, ErrorKind::InvalidArgument, "{err}");
    assert!(err.message.contains("160x120") && err.message.contains("320x240"), "{err}");
}

#[test]
fn tag_detector_refuses_images_it_would_read_out_of() {
    let mut detector = TagDetector::new(&DetectorSettings::default()).expect("detector");
    for (width, height) in [(1, 1), (2, 2), (3, 3), (640, 3), (3, 480), (32768, 4)] {
        let err = detector.detect(&GrayImage::filled(width, height, 128)).expect_err("refused");
        let message = err.to_string();
        assert!(message.contains(&format!("{width}x{height}")) && message.contains("4..=32767"), "{message}");
    }
    for (width, height) in [(4, 4), (4, 480), (640, 4)] {
        assert!(detector.detect(&GrayImage::filled(width, height, 128)).expect("detected").is_empty());
    }
    let decimated = DetectorSettings { quad_decimate: 2.0, ..DetectorSettings::default() };
    let mut detector = TagDetector::new(&decimated).expect("decimated detector");
    let err = detector.detect(&GrayImage::filled(7, 7, 128)).expect_err("7 px at decimation 2");
    assert!(err.to_string().contains("8..=32767"), "{err}");
    for (field, settings) in [
        ("quad_decimate", DetectorSettings { quad_decimate: f32::NAN, ..DetectorSettings::default() }),
        ("quad_sigma", DetectorSettings { quad_sigma: -1.0, ..DetectorSettings::default() }),
        ("threads", DetectorSettings { threads: 0, ..DetectorSettings::default() }),
    ] {
        let err = TagDetector::new(&settings).err().expect("refused setting");
        assert!(err.to_string().contains(field), "{err}");
    }
}
