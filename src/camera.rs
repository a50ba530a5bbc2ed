//! Pinhole camera intrinsics (ViSP's `vpCameraParameters`), with or without ViSP's radial
//! distortion, and the ViSP XML files that hold them.

use crate::input::{in_range, parse_xml, read_text, readable};
use nalgebra::{Vector2, Vector3};
use std::ops::RangeInclusive;
use std::path::Path;

/// Focal lengths px, py accepted, pixels: no real lens and sensor lie outside.
pub const FOCAL_RANGE_PX: RangeInclusive<f64> = 1.0..=1e6;

/// Principal point u0, v0 accepted, pixels (it may lie off a cropped image, not 100 images away).
pub const PRINCIPAL_POINT_RANGE_PX: RangeInclusive<f64> = -1e5..=1e5;

/// Image width and height accepted, pixels.
pub const IMAGE_SIDE_RANGE: RangeInclusive<u32> = 16..=8192;

/// Distortion coefficients accepted (ViSP's `kud`, `kdu`): real lenses lie well inside.
pub const DISTORTION_RANGE: RangeInclusive<f64> = -10.0..=10.0;

/// Perspective projection without distortion: u = u0 + px·x, v = v0 + py·y, with
/// (x, y) = (X/Z, Y/Z) the normalized coordinates.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Intrinsics {
    pub px: f64,
    pub py: f64,
    pub u0: f64,
    pub v0: f64,
}

impl Intrinsics {
    /// Checks the four values against [`FOCAL_RANGE_PX`] and [`PRINCIPAL_POINT_RANGE_PX`]; the
    /// message names the field (`px`, ...).
    pub fn check(&self) -> Result<(), String> {
        in_range("px", self.px, FOCAL_RANGE_PX)?;
        in_range("py", self.py, FOCAL_RANGE_PX)?;
        in_range("u0", self.u0, PRINCIPAL_POINT_RANGE_PX)?;
        in_range("v0", self.v0, PRINCIPAL_POINT_RANGE_PX)?;
        Ok(())
    }

    /// Pixel of normalized coordinates (x, y).
    pub fn to_pixel(&self, normalized: &Vector2<f64>) -> Vector2<f64> {
        Vector2::new(self.u0 + self.px * normalized.x, self.v0 + self.py * normalized.y)
    }

    /// Normalized coordinates of pixel (u, v).
    pub fn to_normalized(&self, pixel: &Vector2<f64>) -> Vector2<f64> {
        Vector2::new((pixel.x - self.u0) / self.px, (pixel.y - self.v0) / self.py)
    }

    /// Pixel of a point in the camera frame; `None` when it is not in front of the camera.
    pub fn project(&self, point: &Vector3<f64>) -> Option<Vector2<f64>> {
        (point.z > 0.0).then(|| self.to_pixel(&Vector2::new(point.x / point.z, point.y / point.z)))
    }

    /// Smallest distance in pixels of points (camera frame) to the border of a `size` image:
    /// negative outside it, −∞ for a point behind the camera.
    pub fn border_margin<'a>(&self, points: impl IntoIterator<Item = &'a Vector3<f64>>, size: (u32, u32)) -> f64 {
        let (w, h) = (size.0 as f64, size.1 as f64);
        points
            .into_iter()
            .map(|p| match self.project(p) {
                Some(px) => px.x.min(w - px.x).min(px.y).min(h - px.y),
                None => f64::NEG_INFINITY,
            })
            .fold(f64::INFINITY, f64::min)
    }
}

/// ViSP's radial distortion (`perspectiveProjWithDistortion`, `vpCameraParameters::
/// initPersProjWithDistortion`): `kud` distorts normalized coordinates into pixels, `kdu`
/// undistorts pixels into normalized coordinates. ViSP keeps the two apart (one is not derived
/// from the other): a calibration estimates both.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Distortion {
    pub kud: f64,
    pub kdu: f64,
}

impl Distortion {
    /// Checks both against [`DISTORTION_RANGE`]; the message names the field.
    pub fn check(&self) -> Result<(), String> {
        in_range("kud", self.kud, DISTORTION_RANGE)?;
        in_range("kdu", self.kdu, DISTORTION_RANGE)?;
        Ok(())
    }
}

/// A camera as ViSP's tracker takes it: intrinsics and, for a calibrated lens, distortion.
/// Pixels and normalized coordinates convert as ViSP's `vpMeterPixelConversion` and
/// `vpPixelMeterConversion` do for the camera's model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibratedCamera {
    pub intrinsics: Intrinsics,
    pub distortion: Option<Distortion>,
}

impl From<Intrinsics> for CalibratedCamera {
    fn from(intrinsics: Intrinsics) -> Self {
        CalibratedCamera { intrinsics, distortion: None }
    }
}

impl CalibratedCamera {
    /// [`Intrinsics::check`] and [`Distortion::check`].
    pub fn check(&self) -> Result<(), String> {
        self.intrinsics.check()?;
        self.distortion.as_ref().map_or(Ok(()), Distortion::check)
    }

    /// Pixel of normalized coordinates (x, y): with distortion u = u0 + px·x·(1 + kud·(x² + y²)),
    /// v likewise.
    pub fn to_pixel(&self, normalized: &Vector2<f64>) -> Vector2<f64> {
        let scale = self.distortion.map_or(1.0, |d| 1.0 + d.kud * normalized.norm_squared());
        self.intrinsics.to_pixel(&(normalized * scale))
    }

    /// Normalized coordinates of pixel (u, v): with distortion x = (u − u0)/px·(1 + kdu·r²),
    /// r² = ((u − u0)/px)² + ((v − v0)/py)², y likewise.
    pub fn to_normalized(&self, pixel: &Vector2<f64>) -> Vector2<f64> {
        let distorted = self.intrinsics.to_normalized(pixel);
        let scale = self.distortion.map_or(1.0, |d| 1.0 + d.kdu * distorted.norm_squared());
        distorted * scale
    }

    /// Pixel of a point in the camera frame; `None` when it is not in front of the camera.
    pub fn project(&self, point: &Vector3<f64>) -> Option<Vector2<f64>> {
        (point.z > 0.0).then(|| self.to_pixel(&Vector2::new(point.x / point.z, point.y / point.z)))
    }
}

/// What a ViSP XML file says about a camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraFile {
    pub intrinsics: Intrinsics,
    /// `kud`, `kdu` of a `perspectiveProjWithDistortion` model (a tracker XML has none).
    pub distortion: Option<Distortion>,
    /// The `perspectiveProjWithoutDistortion` model of a camera that has both.
    pub without_distortion: Option<Intrinsics>,
    /// (width, height) when the file gives it (camera XML does, tracker XML does not).
    pub image_size: Option<(u32, u32)>,
    /// True when the file is a tracker configuration (`<conf>` root, moving-edge settings).
    pub is_tracker_config: bool,
}

impl CameraFile {
    pub fn camera(&self) -> CalibratedCamera {
        CalibratedCamera { intrinsics: self.intrinsics, distortion: self.distortion }
    }

    /// The intrinsics of the camera's model without distortion (the file's only model, or its
    /// `perspectiveProjWithoutDistortion` one beside a distorted one); `what` (the use that
    /// cannot undistort) is named when the file has only a distorted model.
    pub fn undistorted(&self, what: &str) -> Result<Intrinsics, String> {
        match (self.distortion, self.without_distortion) {
            (None, _) => Ok(self.intrinsics),
            (Some(_), Some(intrinsics)) => Ok(intrinsics),
            (Some(d), None) => Err(format!(
                "{what} takes a camera without distortion; this one has kud = {}, kdu = {} \
                 (perspectiveProjWithDistortion) and no perspectiveProjWithoutDistortion model",
                readable(d.kud),
                readable(d.kdu)
            )),
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum CameraFileError {
    #[error("cannot read camera file {path}: {source}")]
    Read { path: String, source: std::io::Error },
    #[error("camera file {path} is not valid XML: {message}")]
    Xml { path: String, message: String },
    #[error("camera file {path}: {message}")]
    Field { path: String, message: String },
}

/// Which `<camera>` of a `vpXmlParserCamera` file to read, as `vpXmlParserCamera::parse` is told:
/// by its `<name>` and by the size of the images it calibrated (within
/// [`IMAGE_SIZE_TOLERANCE_PX`]). What is not given does not filter.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct CameraChoice {
    pub name: Option<String>,
    pub image_size: Option<(u32, u32)>,
}

/// How far (pixels, exclusive) a camera's image size may be from the images' and still be
/// chosen: ViSP's `allowedPixelDiffOnImageSize` (some grabbers give 648×488 for 640×480).
pub const IMAGE_SIZE_TOLERANCE_PX: u32 = 15;

/// Reads intrinsics from a ViSP XML file: either a tracker configuration (`<conf><camera>` with
/// `px py u0 v0`, as `mbt/cube.xml`) or a `vpXmlParserCamera` file (`<root><camera>` with
/// `image_width`, `image_height` and a `<model>` of type `perspectiveProjWithDistortion`, with
/// `px py u0 v0 kud kdu`, or `perspectiveProjWithoutDistortion`, with `px py u0 v0`).
/// `vpXmlParserCamera::parse` reads the model its caller asks for; this reads the one with
/// distortion when the camera has both (a calibrated lens), else the one without. The
/// tracker XML's `<camera>` has no distortion (ViSP's tracker parser reads px py u0 v0 alone).
/// A file of several cameras is read as ViSP reads it: the one `<camera>` that `choice` selects
/// (none, or more than one, is an error listing them). A missing or non-numeric field is an
/// error naming it.
pub fn read_camera_xml(path: &Path, choice: &CameraChoice) -> Result<CameraFile, CameraFileError> {
    let shown = path.display().to_string();
    let text = read_text(path).map_err(|source| CameraFileError::Read { path: shown.clone(), source })?;
    parse_camera_xml(&text, choice).map_err(|e| match e {
        ParseError::Xml(message) => CameraFileError::Xml { path: shown, message },
        ParseError::Field(message) => CameraFileError::Field { path: shown, message },
    })
}

/// Why the text of a camera XML was refused.
#[derive(Debug)]
pub enum ParseError {
    /// Not XML, or beyond the size and depth bounds.
    Xml(String),
    /// A field missing, not a number or out of its range.
    Field(String),
}

/// Parses the text of a camera XML (see [`read_camera_xml`]).
pub fn parse_camera_xml(text: &str, choice: &CameraChoice) -> Result<CameraFile, ParseError> {
    let doc = parse_xml(text).map_err(ParseError::Xml)?;
    camera_of_document(&doc, choice)
}

/// The trimmed text of `parent`'s child `name`.
fn text_of<'a>(parent: roxmltree::Node<'a, '_>, name: &str) -> Option<&'a str> {
    child(parent, name).and_then(|n| n.text()).map(str::trim)
}

/// The `<camera>` of `root` that `choice` selects, as `vpXmlParserCamera::parse` does: its
/// `<name>` equal to the name asked for, its `image_width` and `image_height` each less than
/// [`IMAGE_SIZE_TOLERANCE_PX`] from the size asked for.
fn chosen_camera<'a, 'input>(
    root: roxmltree::Node<'a, 'input>,
    choice: &CameraChoice,
) -> Result<roxmltree::Node<'a, 'input>, ParseError> {
    let cameras: Vec<_> = root.children().filter(|n| n.has_tag_name("camera")).collect();
    let size_of = |camera: roxmltree::Node| -> Option<(u32, u32)> {
        Some((text_of(camera, "image_width")?.parse().ok()?, text_of(camera, "image_height")?.parse().ok()?))
    };
    let near = |a: u32, b: u32| a.abs_diff(b) < IMAGE_SIZE_TOLERANCE_PX;
    let matches = |camera: &roxmltree::Node| {
        choice.name.as_deref().is_none_or(|name| text_of(*camera, "name") == Some(name))
            && choice
                .image_size
                .is_none_or(|(w, h)| matches!(size_of(*camera), Some((cw, ch)) if near(cw, w) && near(ch, h)))
    };
    let chosen: Vec<_> = cameras.iter().filter(|c| matches(c)).collect();
    match chosen.as_slice() {
        [one] => Ok(**one),
        _ if cameras.is_empty() => {
            Err(ParseError::Field(format!("no <camera> element under <{}>", root.tag_name().name())))
        }
        found => {
            let listed: Vec<String> = cameras
                .iter()
                .map(|c| {
                    let name = text_of(*c, "name").unwrap_or("(no name)");
                    match size_of(*c) {
                        Some((w, h)) => format!("`{name}` {w}×{h}"),
                        None => format!("`{name}` (no image size)"),
                    }
                })
                .collect();
            let mut asked = Vec::new();
            if let Some(name) = &choice.name {
                asked.push(format!("name `{name}`"));
            }
            if let Some((w, h)) = choice.image_size {
                asked.push(format!("images of {w}×{h} (± {} px, as ViSP)", IMAGE_SIZE_TOLERANCE_PX - 1));
            }
            let asked = if asked.is_empty() { "no name or image size".to_owned() } else { asked.join(" and ") };
            let verdict = if found.is_empty() {
                "no <camera> matches"
            } else {
                "more than one <camera> matches (give the camera's name)"
            };
            Err(ParseError::Field(format!("{verdict} {asked}; the file has {}", listed.join(", "))))
        }
    }
}

/// The camera of a parsed ViSP XML (tracker configuration or `vpXmlParserCamera` file), the one
/// `choice` selects (a tracker configuration's single `<camera>` has no name: a name is refused).
pub fn camera_of_document(doc: &roxmltree::Document, choice: &CameraChoice) -> Result<CameraFile, ParseError> {
    let root = doc.root_element();
    let is_tracker_config = root.has_tag_name("conf");
    let camera = if is_tracker_config {
        if let Some(name) = &choice.name {
            return Err(ParseError::Field(format!(
                "a camera named `{name}` was asked for; a tracker XML's <camera> has no name"
            )));
        }
        // ViSP's tracker parser reads every <camera> in turn: the last one holds.
        root.children()
            .rfind(|n| n.has_tag_name("camera"))
            .ok_or_else(|| ParseError::Field("no <camera> element under <conf>".into()))?
    } else {
        chosen_camera(root, choice)?
    };
    let number = |parent: roxmltree::Node, name: &str, at: &str| -> Result<f64, ParseError> {
        let node = child(parent, name).ok_or_else(|| ParseError::Field(format!("missing field <{name}> in {at}")))?;
        let text = node.text().unwrap_or("").trim();
        text.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| {
            ParseError::Field(format!("field <{name}> in {at} is `{}`, not a number", crate::input::shorten(text)))
        })
    };
    if is_tracker_config || child(camera, "px").is_some() {
        let at = "<camera>";
        let intrinsics = Intrinsics {
            px: number(camera, "px", at)?,
            py: number(camera, "py", at)?,
            u0: number(camera, "u0", at)?,
            v0: number(camera, "v0", at)?,
        };
        check_focal(&intrinsics)?;
        return Ok(CameraFile {
            intrinsics,
            distortion: None,
            without_distortion: None,
            image_size: None,
            is_tracker_config,
        });
    }
    let model_of = |kind: &str| {
        camera
            .children()
            .filter(|n| n.has_tag_name("model"))
            .find(|m| child(*m, "type").and_then(|t| t.text()).map(str::trim) == Some(kind))
    };
    let (model, at, distorted) = match model_of("perspectiveProjWithDistortion") {
        Some(model) => (model, "<camera><model> (perspectiveProjWithDistortion)", true),
        None => (
            model_of("perspectiveProjWithoutDistortion").ok_or_else(|| {
                ParseError::Field(
                    "missing <model> of type perspectiveProjWithDistortion or perspectiveProjWithoutDistortion \
                     in <camera>"
                        .into(),
                )
            })?,
            "<camera><model>",
            false,
        ),
    };
    let intrinsics_of = |model: roxmltree::Node, at: &str| -> Result<Intrinsics, ParseError> {
        let intrinsics = Intrinsics {
            px: number(model, "px", at)?,
            py: number(model, "py", at)?,
            u0: number(model, "u0", at)?,
            v0: number(model, "v0", at)?,
        };
        check_focal(&intrinsics)?;
        Ok(intrinsics)
    };
    let intrinsics = intrinsics_of(model, at)?;
    let without_distortion = match model_of("perspectiveProjWithoutDistortion") {
        Some(plain) if distorted => Some(intrinsics_of(plain, "<camera><model>")?),
        _ => None,
    };
    let distortion = if distorted {
        let distortion = Distortion { kud: number(model, "kud", at)?, kdu: number(model, "kdu", at)? };
        distortion.check().map_err(|m| ParseError::Field(format!("{at}: {m}")))?;
        Some(distortion)
    } else {
        None
    };
    let side = |name: &str| -> Result<u32, ParseError> {
        let value = number(camera, name, "<camera>")?;
        let (lo, hi) = (*IMAGE_SIDE_RANGE.start(), *IMAGE_SIDE_RANGE.end());
        if value.fract() != 0.0 || value < lo as f64 || value > hi as f64 {
            return Err(ParseError::Field(format!(
                "field <{name}> in <camera> is {}, not a whole number of pixels in {lo}..={hi}",
                readable(value)
            )));
        }
        Ok(value as u32)
    };
    let size = (side("image_width")?, side("image_height")?);
    Ok(CameraFile { intrinsics, distortion, without_distortion, image_size: Some(size), is_tracker_config: false })
}

fn child<'a, 'input>(parent: roxmltree::Node<'a, 'input>, name: &str) -> Option<roxmltree::Node<'a, 'input>> {
    parent.children().find(|n| n.has_tag_name(name))
}

fn check_focal(intrinsics: &Intrinsics) -> Result<(), ParseError> {
    intrinsics.check().map_err(|m| ParseError::Field(format!("<camera>: {m}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tracker_config_camera() {
        let xml = "<?xml version=\"1.0\"?><conf><camera><u0>338.7</u0><v0>234.5</v0><px>547.7</px><py>542.0</py></camera></conf>";
        let file = parse_camera_xml(xml, &CameraChoice::default()).expect("valid");
        assert_eq!(file.intrinsics.px, 547.7);
        assert!(file.is_tracker_config);
        assert_eq!(file.image_size, None);
    }

    /// Three cameras: `a` 640×480 (px 600), `b` 320×240 (px 300), `a` 1280×960 (px 1200).
    fn three_cameras() -> String {
        let camera = |name: &str, w: u32, h: u32, px: u32| {
            format!(
                "<camera><name>{name}</name><image_width>{w}</image_width><image_height>{h}</image_height>\
                 <model><type>perspectiveProjWithoutDistortion</type><px>{px}</px><py>{px}</py>\
                 <u0>{}</u0><v0>{}</v0></model></camera>",
                w / 2,
                h / 2
            )
        };
        format!(
            "<root>{}{}{}</root>",
            camera("a", 640, 480, 600),
            camera("b", 320, 240, 300),
            camera("a", 1280, 960, 1200)
        )
    }

    #[test]
    fn the_camera_is_chosen_by_name_and_image_size_as_visp_does() {
        let xml = three_cameras();
        let px = |name: Option<&str>, image_size: Option<(u32, u32)>| {
            let choice = CameraChoice { name: name.map(str::to_owned), image_size };
            parse_camera_xml(&xml, &choice).map(|f| f.intrinsics.px).map_err(|e| match e {
                ParseError::Xml(m) | ParseError::Field(m) => m,
            })
        };
        assert_eq!(px(Some("b"), None).ok(), Some(300.0));
        assert_eq!(px(None, Some((640, 480))).ok(), Some(600.0));
        // A grabber's 648×488 is ViSP's 640×480 (less than 15 px off); 655 is not.
        assert_eq!(px(None, Some((648, 488))).ok(), Some(600.0));
        assert_eq!(px(Some("a"), Some((1280, 960))).ok(), Some(1200.0));
        let ambiguous = px(Some("a"), None).expect_err("two cameras named a");
        assert!(ambiguous.contains("more than one") && ambiguous.contains("`a` 1280×960"), "{ambiguous}");
        let none = px(None, Some((655, 480))).expect_err("no camera of that size");
        assert!(none.contains("no <camera> matches images of 655×480"), "{none}");
        let unnamed = px(Some("c"), Some((640, 480))).expect_err("no camera c");
        assert!(unnamed.contains("name `c`") && unnamed.contains("`b` 320×240"), "{unnamed}");
        assert!(px(None, None).expect_err("three cameras").contains("more than one"));
        let config = "<conf><camera><u0>1</u0><v0>1</v0><px>500</px><py>500</py></camera></conf>";
        let choice = CameraChoice { name: Some("a".into()), image_size: None };
        assert!(parse_camera_xml(config, &choice).is_err(), "a tracker XML's camera has no name");
    }

    #[test]
    fn camera_xml_with_model() {
        let xml = "<root><camera><name>c</name><image_width>640</image_width><image_height>480</image_height>\
            <model><type>perspectiveProjWithoutDistortion</type><px>600</px><py>601</py><u0>320</u0><v0>240</v0></model>\
            </camera></root>";
        let file = parse_camera_xml(xml, &CameraChoice::default()).expect("valid");
        assert_eq!(file.image_size, Some((640, 480)));
        assert_eq!(file.intrinsics.py, 601.0);
    }

    #[test]
    fn distortion_model_is_read_and_preferred() {
        let model = |kind: &str, extra: &str| {
            format!("<model><type>{kind}</type><px>600</px><py>601</py><u0>320</u0><v0>240</v0>{extra}</model>")
        };
        let xml = format!(
            "<root><camera><image_width>640</image_width><image_height>480</image_height>{}{}</camera></root>",
            model("perspectiveProjWithoutDistortion", ""),
            model("perspectiveProjWithDistortion", "<kud>-0.05</kud><kdu>0.0529</kdu>")
        );
        let file = parse_camera_xml(&xml, &CameraChoice::default()).expect("valid");
        assert_eq!(file.distortion, Some(Distortion { kud: -0.05, kdu: 0.0529 }));
        assert_eq!(file.undistorted("landmark").map(|i| i.py), Ok(601.0), "the model without distortion beside");
        let only = xml.replace("perspectiveProjWithoutDistortion", "unknown");
        let file = parse_camera_xml(&only, &CameraChoice::default()).expect("valid");
        assert!(file.undistorted("landmark").is_err_and(|m| m.contains("kud = -0.05")));
        let xml = xml.replace("<kdu>0.0529</kdu>", "<kdu>nan</kdu>");
        match parse_camera_xml(&xml, &CameraChoice::default()) {
            Err(ParseError::Field(m)) => assert!(m.contains("<kdu>") && m.contains("nan"), "{m}"),
            other => panic!("expected a field error, got {other:?}"),
        }
        let xml = xml.replace("<kdu>nan</kdu>", "");
        match parse_camera_xml(&xml, &CameraChoice::default()) {
            Err(ParseError::Field(m)) => assert!(m.contains("missing field <kdu>"), "{m}"),
            other => panic!("expected a field error, got {other:?}"),
        }
    }

    /// ViSP's formulas (vpMeterPixelConversion, vpPixelMeterConversion) on a hand-computed point.
    #[test]
    fn distorted_conversions() {
        let camera = CalibratedCamera {
            intrinsics: Intrinsics { px: 600.0, py: 500.0, u0: 320.0, v0: 240.0 },
            distortion: Some(Distortion { kud: -0.05, kdu: 0.06 }),
        };
        let pixel = camera.to_pixel(&Vector2::new(0.3, -0.4));
        // r² = 0.25: u = 320 + 600·0.3·(1 − 0.0125), v = 240 − 500·0.4·(1 − 0.0125).
        assert!((pixel - Vector2::new(497.75, 42.5)).norm() < 1e-12, "{pixel}");
        let back = camera.to_normalized(&Vector2::new(500.0, 40.0));
        // x_d = 0.3, y_d = −0.4, r² = 0.25: scale 1.015.
        assert!((back - Vector2::new(0.3045, -0.406)).norm() < 1e-12, "{back}");
        let plain = CalibratedCamera::from(camera.intrinsics);
        assert_eq!(plain.to_pixel(&Vector2::new(0.3, -0.4)), camera.intrinsics.to_pixel(&Vector2::new(0.3, -0.4)));
    }

    #[test]
    fn missing_field_is_named() {
        let xml = "<conf><camera><u0>1</u0><v0>2</v0><px>3</px></camera></conf>";
        match parse_camera_xml(xml, &CameraChoice::default()) {
            Err(ParseError::Field(m)) => assert!(m.contains("<py>"), "{m}"),
            _ => panic!("expected a field error"),
        }
        let xml = "<conf><camera><u0>1</u0><v0>2</v0><px>3</px><py>abc</py></camera></conf>";
        match parse_camera_xml(xml, &CameraChoice::default()) {
            Err(ParseError::Field(m)) => assert!(m.contains("abc"), "{m}"),
            _ => panic!("expected a field error"),
        }
    }
}
