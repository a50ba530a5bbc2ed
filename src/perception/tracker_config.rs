//! ViSP's edge-tracker XML (`<conf>`, as `mbt/cube.xml`) read and checked in Rust, then applied
//! through the tracker's setters.
//!
//! ViSP's own `loadConfigFile` accepts any number: a mask size of 65536 makes `vpMe::initMask`
//! write out of bounds (a segfault), `<step>0` or `<mu1>abc` pass, and a bad value comes back
//! as "Can't open XML file". Here every value is checked against a named range and the error
//! names the file, the element and the range. As in ViSP, an element that is absent keeps the
//! tracker's current value. Every element ViSP 3.5's `vpMbtXmlGenericParser` reads is read in
//! every place it reads it: `<sample><step>` inside `<ecm>` or at the top level (as
//! `mbt-depth/castel/chateau.xml` has it; the later in the file wins, as in ViSP). The `<klt>`
//! block is read and checked too (it is used when the program chooses the edge + KLT hybrid);
//! the blocks of ViSP's other trackers (`<depth_normal>`, `<depth_dense>`,
//! `<projection_error>`) are known and, as by ViSP's edge tracker, not used. An element ViSP
//! does not know, or one given twice in the same block, is an error naming it and its line.

use crate::camera::{camera_of_document, CameraChoice, Intrinsics, ParseError};
use crate::input::{in_range, parse_xml, read_text, shorten, whole_in_range};
use crate::visp::{EdgeTracker, KltSettings, LevelOfDetail, MovingEdgeSettings, VispError};
use std::ops::RangeInclusive;
use std::path::Path;

/// Face angles accepted, degrees from the face normal.
pub const FACE_ANGLE_RANGE_DEG: RangeInclusive<f64> = 0.0..=90.0;
/// Clipping distances accepted, metres.
pub const CLIPPING_RANGE_M: RangeInclusive<f64> = 1e-4..=1e4;
/// Level-of-detail line length accepted, pixels.
pub const LOD_LINE_LENGTH_RANGE_PX: RangeInclusive<f64> = 0.0..=1e4;
/// Level-of-detail polygon area accepted, square pixels.
pub const LOD_POLYGON_AREA_RANGE_PX2: RangeInclusive<f64> = 0.0..=1e8;

/// The moving-edge values a file sets (`<ecm>`); `None` keeps the tracker's.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MovingEdgeValues {
    pub mask_size: Option<u32>,
    pub mask_number: Option<u32>,
    pub range: Option<u32>,
    pub threshold: Option<f64>,
    pub mu1: Option<f64>,
    pub mu2: Option<f64>,
    pub sample_step: Option<f64>,
}

impl MovingEdgeValues {
    /// `base` with the values this file sets.
    pub fn over(&self, base: &MovingEdgeSettings) -> MovingEdgeSettings {
        MovingEdgeSettings {
            mask_size: self.mask_size.unwrap_or(base.mask_size),
            mask_number: self.mask_number.unwrap_or(base.mask_number),
            range: self.range.unwrap_or(base.range),
            threshold: self.threshold.unwrap_or(base.threshold),
            mu1: self.mu1.unwrap_or(base.mu1),
            mu2: self.mu2.unwrap_or(base.mu2),
            sample_step: self.sample_step.unwrap_or(base.sample_step),
        }
    }
}

/// The KLT values a file sets (`<klt>`); `None` keeps the defaults'.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct KltValues {
    pub mask_border: Option<u32>,
    pub max_features: Option<u32>,
    pub window_size: Option<u32>,
    pub quality: Option<f64>,
    pub min_distance: Option<f64>,
    pub harris: Option<f64>,
    pub block_size: Option<u32>,
    pub pyramid_levels: Option<u32>,
}

impl KltValues {
    /// `base` with the values this file sets.
    pub fn over(&self, base: &KltSettings) -> KltSettings {
        KltSettings {
            max_features: self.max_features.unwrap_or(base.max_features),
            window_size: self.window_size.unwrap_or(base.window_size),
            quality: self.quality.unwrap_or(base.quality),
            min_distance: self.min_distance.unwrap_or(base.min_distance),
            harris: self.harris.unwrap_or(base.harris),
            block_size: self.block_size.unwrap_or(base.block_size),
            pyramid_levels: self.pyramid_levels.unwrap_or(base.pyramid_levels),
            mask_border: self.mask_border.unwrap_or(base.mask_border),
        }
    }
}

/// Which faces are tracked (`<face>`); angles in degrees as in the file.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FaceValues {
    pub angle_appear_deg: Option<f64>,
    pub angle_disappear_deg: Option<f64>,
    pub near_clipping_m: Option<f64>,
    pub far_clipping_m: Option<f64>,
    pub fov_clipping: Option<bool>,
}

/// A checked tracker XML.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TrackerConfig {
    pub moving_edge: MovingEdgeValues,
    /// `<camera>` px, py, u0, v0, when the file has the block.
    pub camera: Option<Intrinsics>,
    pub face: FaceValues,
    /// `<lod>`, when the file has the block.
    pub level_of_detail: Option<LevelOfDetail>,
    /// `<klt>`: what the hybrid takes over [`KltSettings::default`].
    pub klt: KltValues,
}

#[derive(Debug, thiserror::Error)]
pub enum TrackerConfigError {
    #[error("cannot read tracker settings {path}: {source}")]
    Read { path: String, source: std::io::Error },
    #[error("tracker settings {path}: {message}")]
    Content { path: String, message: String },
}

impl TrackerConfig {
    /// Reads and checks a tracker XML.
    pub fn read(path: &Path) -> Result<Self, TrackerConfigError> {
        let shown = path.display().to_string();
        let text = read_text(path).map_err(|source| TrackerConfigError::Read { path: shown.clone(), source })?;
        parse_tracker_config(&text).map_err(|message| TrackerConfigError::Content { path: shown, message })
    }

    /// Sets the tracker from the file, in ViSP's order (camera, faces, level of detail, edges).
    /// The level of detail also applies to a model loaded afterwards.
    pub fn apply(&self, tracker: &mut EdgeTracker) -> Result<(), VispError> {
        if let Some(camera) = &self.camera {
            tracker.set_camera(camera)?;
        }
        let face = &self.face;
        if face.angle_appear_deg.is_some() || face.angle_disappear_deg.is_some() {
            tracker.set_face_angles(
                face.angle_appear_deg.map(f64::to_radians),
                face.angle_disappear_deg.map(f64::to_radians),
            )?;
        }
        if face.near_clipping_m.is_some() || face.far_clipping_m.is_some() || face.fov_clipping.is_some() {
            tracker.set_clipping(face.near_clipping_m, face.far_clipping_m, face.fov_clipping.unwrap_or(false))?;
        }
        if let Some(lod) = &self.level_of_detail {
            tracker.set_level_of_detail(lod)?;
        }
        let moving_edge = self.moving_edge.over(&tracker.moving_edge()?);
        tracker.set_moving_edge(&moving_edge)
    }
}

/// Parses and checks the text of a tracker XML; the message names the element and its range.
pub fn parse_tracker_config(text: &str) -> Result<TrackerConfig, String> {
    let doc = parse_xml(text).map_err(|m| format!("not valid XML: {m}"))?;
    let root = doc.root_element();
    if !root.has_tag_name("conf") {
        return Err(format!("the root element is <{}>, not <conf>", shorten(root.tag_name().name())));
    }
    check_elements(&doc, root, CONF_ELEMENTS, "<conf>")?;
    let mut config = TrackerConfig::default();
    if let Some(ecm) = last_child(root, "ecm") {
        let me = &mut config.moving_edge;
        let at = |path: &[&str]| element(ecm, path);
        me.mask_size = whole(at(&["mask", "size"]), "<ecm><mask><size>", MovingEdgeSettings::MASK_SIZE_RANGE)?;
        me.mask_number =
            whole(at(&["mask", "nb_mask"]), "<ecm><mask><nb_mask>", MovingEdgeSettings::MASK_NUMBER_RANGE)?;
        me.range = whole(at(&["range", "tracking"]), "<ecm><range><tracking>", MovingEdgeSettings::SEARCH_RANGE_PX)?;
        me.threshold = real(
            at(&["contrast", "edge_threshold"]),
            "<ecm><contrast><edge_threshold>",
            MovingEdgeSettings::EDGE_THRESHOLD_RANGE,
        )?;
        me.mu1 = real(at(&["contrast", "mu1"]), "<ecm><contrast><mu1>", MovingEdgeSettings::MU_RANGE)?;
        me.mu2 = real(at(&["contrast", "mu2"]), "<ecm><contrast><mu2>", MovingEdgeSettings::MU_RANGE)?;
    }
    // ViSP sets the sample step from `<ecm><sample>` and from a top-level `<sample>` as it meets
    // them: the later one in the file wins.
    let inner = last_child(root, "ecm").and_then(|ecm| last_child(ecm, "sample")).map(|n| (n, "<ecm><sample><step>"));
    let outer = last_child(root, "sample").map(|n| (n, "<sample><step>"));
    let mut samples: Vec<_> = inner.into_iter().chain(outer).collect();
    samples.sort_by_key(|(n, _)| n.range().start);
    for (sample, name) in samples {
        if let Some(step) = whole_step(element(sample, &["step"]), name)? {
            config.moving_edge.sample_step = Some(step);
        }
    }
    if let Some(klt) = last_child(root, "klt") {
        let k = &mut config.klt;
        let at = |name: &str| element(klt, &[name]);
        k.mask_border = whole(at("mask_border"), "<klt><mask_border>", KltSettings::MASK_BORDER_RANGE_PX)?;
        k.max_features = whole(at("max_features"), "<klt><max_features>", KltSettings::MAX_FEATURES_RANGE)?;
        k.window_size = whole(at("window_size"), "<klt><window_size>", KltSettings::WINDOW_SIZE_RANGE_PX)?;
        k.quality = real(at("quality"), "<klt><quality>", KltSettings::QUALITY_RANGE)?;
        k.min_distance = real(at("min_distance"), "<klt><min_distance>", KltSettings::MIN_DISTANCE_RANGE_PX)?;
        k.harris = real(at("harris"), "<klt><harris>", KltSettings::HARRIS_RANGE)?;
        k.block_size = whole(at("size_block"), "<klt><size_block>", KltSettings::BLOCK_SIZE_RANGE_PX)?;
        k.pyramid_levels = whole(at("pyramid_lvl"), "<klt><pyramid_lvl>", KltSettings::PYRAMID_LEVELS_RANGE)?;
        k.over(&KltSettings::default()).check().map_err(|m| format!("<klt>: {m}"))?;
    }
    if last_child(root, "camera").is_some() {
        let camera = camera_of_document(&doc, &CameraChoice::default()).map_err(|e| match e {
            ParseError::Xml(m) | ParseError::Field(m) => m,
        })?;
        config.camera = Some(camera.intrinsics);
    }
    if let Some(face) = last_child(root, "face") {
        let f = &mut config.face;
        let at = |name: &str| element(face, &[name]);
        f.angle_appear_deg = real(at("angle_appear"), "<face><angle_appear>", FACE_ANGLE_RANGE_DEG)?;
        f.angle_disappear_deg = real(at("angle_disappear"), "<face><angle_disappear>", FACE_ANGLE_RANGE_DEG)?;
        f.near_clipping_m = real(at("near_clipping"), "<face><near_clipping>", CLIPPING_RANGE_M)?;
        f.far_clipping_m = real(at("far_clipping"), "<face><far_clipping>", CLIPPING_RANGE_M)?;
        f.fov_clipping = flag(at("fov_clipping"), "<face><fov_clipping>")?;
        if let (Some(near), Some(far)) = (f.near_clipping_m, f.far_clipping_m) {
            if near >= far {
                return Err(format!("<face><near_clipping> {near} m is not below <far_clipping> {far} m"));
            }
        }
    }
    if let Some(lod) = last_child(root, "lod") {
        let at = |name: &str| element(lod, &[name]);
        let line = real(at("min_line_length_threshold"), "<lod><min_line_length_threshold>", LOD_LINE_LENGTH_RANGE_PX)?;
        let area =
            real(at("min_polygon_area_threshold"), "<lod><min_polygon_area_threshold>", LOD_POLYGON_AREA_RANGE_PX2)?;
        config.level_of_detail = Some(LevelOfDetail {
            enabled: flag(at("use_lod"), "<lod><use_lod>")?.unwrap_or(false),
            // ViSP's defaults for the thresholds the file leaves out.
            min_line_length_px: line.unwrap_or(50.0),
            min_polygon_area_px2: area.unwrap_or(2500.0),
        });
    }
    Ok(config)
}

/// An element ViSP 3.5's tracker XML parser knows, with the elements it reads inside.
struct Known {
    name: &'static str,
    children: &'static [Known],
}

const fn leaf(name: &'static str) -> Known {
    Known { name, children: &[] }
}

const SAMPLING_STEP: &[Known] = &[leaf("step_X"), leaf("step_Y")];

/// What ViSP 3.5's `vpMbtXmlGenericParser` reads under `<conf>`, everywhere it reads it.
const CONF_ELEMENTS: &[Known] = &[
    Known {
        name: "camera",
        children: &[leaf("u0"), leaf("v0"), leaf("px"), leaf("py"), leaf("height"), leaf("width")],
    },
    Known {
        name: "face",
        children: &[
            leaf("angle_appear"),
            leaf("angle_disappear"),
            leaf("near_clipping"),
            leaf("far_clipping"),
            leaf("fov_clipping"),
        ],
    },
    Known {
        name: "lod",
        children: &[leaf("use_lod"), leaf("min_line_length_threshold"), leaf("min_polygon_area_threshold")],
    },
    Known {
        name: "ecm",
        children: &[
            Known { name: "mask", children: &[leaf("size"), leaf("nb_mask")] },
            Known { name: "range", children: &[leaf("tracking")] },
            Known { name: "contrast", children: &[leaf("edge_threshold"), leaf("mu1"), leaf("mu2")] },
            Known { name: "sample", children: &[leaf("step")] },
        ],
    },
    Known { name: "sample", children: &[leaf("step")] },
    Known {
        name: "klt",
        children: &[
            leaf("mask_border"),
            leaf("max_features"),
            leaf("window_size"),
            leaf("quality"),
            leaf("min_distance"),
            leaf("harris"),
            leaf("size_block"),
            leaf("pyramid_lvl"),
        ],
    },
    Known {
        name: "depth_normal",
        children: &[
            leaf("feature_estimation_method"),
            Known {
                name: "PCL_plane_estimation",
                children: &[leaf("method"), leaf("ransac_max_iter"), leaf("ransac_threshold")],
            },
            Known { name: "sampling_step", children: SAMPLING_STEP },
        ],
    },
    Known { name: "depth_dense", children: &[Known { name: "sampling_step", children: SAMPLING_STEP }] },
    Known { name: "projection_error", children: &[leaf("sample_step"), leaf("kernel_size")] },
];

/// Refuses, with its name and line, an element under `parent` that ViSP does not read there, or
/// one given twice (ViSP would apply both, in order; one is unambiguous).
fn check_elements(
    doc: &roxmltree::Document,
    parent: roxmltree::Node,
    known: &[Known],
    path: &str,
) -> Result<(), String> {
    let mut seen: Vec<&str> = Vec::new();
    for child in parent.children().filter(|n| n.is_element()) {
        let name = child.tag_name().name();
        let line = doc.text_pos_at(child.range().start).row;
        let Some(entry) = known.iter().find(|k| k.name == name) else {
            let expected: Vec<&str> = known.iter().map(|k| k.name).collect();
            let inside = if expected.is_empty() {
                "a value, with no element inside".to_owned()
            } else {
                format!("one of <{}>", expected.join(">, <"))
            };
            return Err(format!(
                "line {line}: <{}> is not an element ViSP reads in {path} (it takes {inside})",
                shorten(name)
            ));
        };
        if seen.contains(&name) {
            return Err(format!("line {line}: <{name}> appears twice in {path}"));
        }
        seen.push(name);
        check_elements(doc, child, entry.children, &format!("{path}<{name}>"))?;
    }
    Ok(())
}

/// `<step>`: ViSP reads it as a whole number of pixels.
fn whole_step(text: Option<&str>, name: &str) -> Result<Option<f64>, String> {
    let Some(text) = text else { return Ok(None) };
    let range = MovingEdgeSettings::SAMPLE_STEP_RANGE_PX;
    let wide = (range.start().ceil() as u64)..=(*range.end() as u64);
    whole_in_range(name, text, wide).map(|v| Some(v as f64))
}

/// The last child element named `name` (ViSP keeps the last value of a repeated element).
fn last_child<'a, 'input>(parent: roxmltree::Node<'a, 'input>, name: &str) -> Option<roxmltree::Node<'a, 'input>> {
    parent.children().rfind(|n| n.has_tag_name(name))
}

/// The text of the element at `path` under `parent`, when there is one.
fn element<'a>(parent: roxmltree::Node<'a, '_>, path: &[&str]) -> Option<&'a str> {
    let mut node = parent;
    for name in path {
        node = last_child(node, name)?;
    }
    Some(node.text().unwrap_or(""))
}

fn real(text: Option<&str>, name: &str, range: RangeInclusive<f64>) -> Result<Option<f64>, String> {
    let Some(text) = text else { return Ok(None) };
    let trimmed = text.trim();
    let value = trimmed.parse::<f64>().map_err(|_| {
        format!(
            "{name} = `{}` is not a number (allowed range [{}, {}])",
            shorten(trimmed),
            crate::input::readable(*range.start()),
            crate::input::readable(*range.end())
        )
    })?;
    in_range(name, value, range).map(Some)
}

fn whole(text: Option<&str>, name: &str, range: RangeInclusive<u32>) -> Result<Option<u32>, String> {
    let Some(text) = text else { return Ok(None) };
    let wide = u64::from(*range.start())..=u64::from(*range.end());
    whole_in_range(name, text, wide).map(|v| Some(v as u32))
}

fn flag(text: Option<&str>, name: &str) -> Result<Option<bool>, String> {
    let Some(text) = text else { return Ok(None) };
    match text.trim() {
        "0" => Ok(Some(false)),
        "1" => Ok(Some(true)),
        other => Err(format!("{name} = `{}` is not 0 or 1", shorten(other))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CUBE: &str = "<?xml version=\"1.0\"?><conf><ecm><mask><size>5</size><nb_mask>180</nb_mask></mask>\
        <range><tracking>7</tracking></range><contrast><edge_threshold>5000</edge_threshold><mu1>0.5</mu1>\
        <mu2>0.5</mu2></contrast><sample><step>4</step></sample></ecm><klt><max_features>300</max_features></klt>\
        <camera><u0>338.7</u0><v0>234.5</v0><px>547.7</px><py>542.0</py></camera><face><angle_appear>65</angle_appear>\
        <angle_disappear>75</angle_disappear><near_clipping>0.1</near_clipping><far_clipping>0.90</far_clipping>\
        <fov_clipping>1</fov_clipping></face></conf>";

    #[test]
    fn reads_the_cube_settings() {
        let config = parse_tracker_config(CUBE).expect("valid");
        assert_eq!(config.moving_edge.over(&MovingEdgeSettings::default()), MovingEdgeSettings::default());
        assert_eq!(config.camera.map(|c| c.px), Some(547.7));
        assert_eq!(config.face.angle_appear_deg, Some(65.0));
        assert_eq!(config.face.fov_clipping, Some(true));
        assert_eq!(config.level_of_detail, None);
        let klt = config.klt.over(&KltSettings::default());
        assert_eq!(klt, KltSettings { max_features: 300, ..KltSettings::default() });
    }

    #[test]
    fn applies_to_a_tracker_before_and_after_its_model() {
        let with_lod = CUBE.replace(
            "</conf>",
            "<lod><use_lod>1</use_lod><min_line_length_threshold>20</min_line_length_threshold></lod></conf>",
        );
        let config = parse_tracker_config(&with_lod).expect("valid");
        assert_eq!(
            config.level_of_detail,
            Some(LevelOfDetail { enabled: true, min_line_length_px: 20.0, min_polygon_area_px2: 2500.0 })
        );
        let mut tracker = EdgeTracker::new().expect("tracker");
        config.apply(&mut tracker).expect("applied");
        let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/models/hex_prism.cao");
        tracker.load_model(&model).expect("model after the settings");
        assert_eq!(tracker.moving_edge().expect("edges"), MovingEdgeSettings::default());
        assert_eq!(tracker.camera().expect("camera"), [547.7, 542.0, 338.7, 234.5]);
        config.apply(&mut tracker).expect("applied again with the model loaded");
    }

    /// ViSP's `mbt-depth/castel/chateau.xml` puts `<sample>` at the top level; the later of
    /// the two places wins, as in ViSP.
    #[test]
    fn the_sample_step_is_read_where_visp_reads_it() {
        let outer = CUBE.replace("<sample><step>4</step></sample></ecm>", "</ecm><sample><step>5</step></sample>");
        assert_eq!(parse_tracker_config(&outer).expect("valid").moving_edge.sample_step, Some(5.0));
        let both = CUBE.replace("</ecm>", "</ecm><sample><step>6</step></sample>");
        assert_eq!(parse_tracker_config(&both).expect("valid").moving_edge.sample_step, Some(6.0));
        let before = CUBE.replace("<conf><ecm>", "<conf><sample><step>6</step></sample><ecm>");
        assert_eq!(parse_tracker_config(&before).expect("valid").moving_edge.sample_step, Some(4.0));
        let unknown = CUBE.replace("<face>", "<face><angle_apear>60</angle_apear>");
        let message = parse_tracker_config(&unknown).expect_err("unknown element");
        assert!(message.contains("line 1: <angle_apear> is not an element ViSP reads in <conf><face>"), "{message}");
        let twice = CUBE.replace("<face>", "<face><angle_appear>60</angle_appear>");
        assert!(parse_tracker_config(&twice).is_err_and(|m| m.contains("<angle_appear> appears twice")));
        let other = CUBE.replace(
            "</conf>",
            "<depth_normal><sampling_step><step_X>2</step_X></sampling_step></depth_normal></conf>",
        );
        assert!(parse_tracker_config(&other).is_ok(), "ViSP's other trackers' blocks are known");
    }

    #[test]
    fn errors_name_the_element_and_the_range() {
        let cases = [
            ("<size>5</size>", "<size>65536</size>", "<ecm><mask><size> = 65536", "3..=31"),
            ("<nb_mask>180</nb_mask>", "<nb_mask>0</nb_mask>", "<ecm><mask><nb_mask> = 0", "1..=360"),
            ("<step>4</step>", "<step>0</step>", "<ecm><sample><step> = 0", "1..=1000"),
            ("<mu1>0.5</mu1>", "<mu1>abc</mu1>", "<ecm><contrast><mu1> = `abc`", "[0, 1]"),
            ("<px>547.7</px>", "<px>1e-300</px>", "px = 1e-300", "[1, 1e6]"),
            ("<far_clipping>0.90</far_clipping>", "<far_clipping>0.01</far_clipping>", "near_clipping", "not below"),
            ("<fov_clipping>1</fov_clipping>", "<fov_clipping>yes</fov_clipping>", "fov_clipping", "0 or 1"),
            (
                "<max_features>300</max_features>",
                "<max_features>0</max_features>",
                "<klt><max_features> = 0",
                "1..=100000",
            ),
            ("<max_features>300</max_features>", "<window_size>6</window_size>", "<klt>: window size = 6", "odd"),
        ];
        for (good, bad, names, range) in cases {
            let message = parse_tracker_config(&CUBE.replace(good, bad)).expect_err(bad);
            assert!(message.contains(names) && message.contains(range), "{bad}: {message}");
        }
    }
}
