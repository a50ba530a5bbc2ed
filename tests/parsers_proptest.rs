//! No text given to the input parsers panics: arbitrary strings and mutations of valid files
//! (a byte changed, a span deleted or repeated, a number replaced by an extreme one).

use constrained_servo::camera::{parse_camera_xml, CameraChoice, Intrinsics};
use constrained_servo::campaign::poses::parse_poses;
use constrained_servo::geometry::parse_pose_text;
use constrained_servo::perception::init_pose::{parse_init_points_text, parse_init_pose, parse_yaml_pose};
use constrained_servo::perception::landmark_target::LandmarkTarget;
use constrained_servo::perception::stream::{ImagePattern, StreamSpec};
use constrained_servo::perception::tracker_config::parse_tracker_config;
use constrained_servo::world::cad::parse_cao;
use constrained_servo::world::scenario::Scenario;
use nalgebra::Point3;
use proptest::prelude::*;

const MBT: &str = "/usr/share/visp-images-data/ViSP-images/mbt";

fn valid_files() -> Vec<String> {
    let read = |p: &str| std::fs::read_to_string(p).unwrap_or_default();
    vec![
        read(&format!("{MBT}/cube.xml")),
        read(&format!("{MBT}/cube.cao")),
        read(&format!("{MBT}/cube.0.pos")),
        read(&format!("{MBT}/cube.init")),
        read(concat!(env!("CARGO_MANIFEST_DIR"), "/data/models/hex_prism.xml")),
        read(concat!(env!("CARGO_MANIFEST_DIR"), "/data/models/hex_prism.cao")),
        read(concat!(env!("CARGO_MANIFEST_DIR"), "/data/scenarios/world_default.toml")),
        "rows: 4\ncols: 4\ndata: \n  - [1, 0, 0, 0.1]\n  - [0, -1, 0, 0.2]\n  - [0, 0, -1, 0.5]\n  - [0, 0, 0, 1]\n"
            .into(),
        "4\n0 0 0\n0 0 0.084\n-0.084 0 0.084\n-0.084 0.084 0.084\n4\n240 320\n200 330\n210 280\n180 270\n".into(),
        "tx,ty,tz,tux,tuy,tuz\n0,0,0.5,3.14,0,0\n0.01 0 0.6 3.1 0.1 0\n".into(),
        "<root><camera><image_width>640</image_width><image_height>480</image_height><model>\
         <type>perspectiveProjWithoutDistortion</type><px>600</px><py>600</py><u0>320</u0><v0>240</v0>\
         </model></camera></root>"
            .into(),
        read(concat!(env!("CARGO_MANIFEST_DIR"), "/data/targets/paper_landmark.toml")),
    ]
}

const EXTREMES: [&str; 12] = [
    "0",
    "-1",
    "1e308",
    "-1e308",
    "1e-300",
    "NaN",
    "inf",
    "65536",
    "4000000000",
    "18446744073709551615",
    "1e18",
    "abc",
];

/// Every parser on one text; none may panic, whatever it returns.
fn parse_everything(text: &str) {
    let camera = Intrinsics { px: 600.0, py: 600.0, u0: 320.0, v0: 240.0 }.into();
    let nodes = [Point3::new(0.0, 0.0, 0.0), Point3::new(0.05, 0.0, 0.0)];
    let _ = parse_camera_xml(text, &CameraChoice::default());
    let _ = parse_tracker_config(text);
    let _ = parse_cao(text);
    let _ = parse_pose_text(text);
    let _ = parse_yaml_pose(text);
    let _ = parse_init_points_text(text);
    for extension in [None, Some("pos"), Some("yml"), Some("init"), Some("txt")] {
        let _ = parse_init_pose(text, extension, &camera);
    }
    let _ = parse_poses(text, &nodes);
    let _ = Scenario::parse(text);
    let _ = LandmarkTarget::parse(text, "proptest");
    let line = text.lines().next().unwrap_or("");
    let _ = ImagePattern::parse(line).map(|p| (p.path(7), p.index_of(line)));
    let _ = StreamSpec::parse(line);
}

/// A valid file changed at `at` (a fraction of its length) in one of five ways.
fn mutate(text: &str, kind: u8, at: f64, len: usize, extreme: usize, byte: u8) -> String {
    let chars: Vec<char> = text.chars().collect();
    let i = ((chars.len() as f64) * at) as usize;
    let i = i.min(chars.len());
    let j = (i + len).min(chars.len());
    let (head, tail) = (chars[..i].iter().collect::<String>(), chars[j..].iter().collect::<String>());
    let middle: String = chars[i..j].iter().collect();
    match kind % 5 {
        0 => format!("{head}{tail}"),
        1 => format!("{head}{}{middle}{tail}", middle.repeat(3)),
        2 => format!("{head}{}{tail}", char::from(byte)),
        3 => {
            // Replace the number starting at or after i by an extreme value.
            let rest: String = chars[i..].iter().collect();
            match rest.find(|c: char| c.is_ascii_digit()) {
                Some(k) => {
                    let start = i + rest[..k].chars().count();
                    let end = chars[start..]
                        .iter()
                        .position(|c| !(c.is_ascii_digit() || *c == '.' || *c == 'e' || *c == '-'))
                        .map_or(chars.len(), |n| start + n);
                    let before: String = chars[..start].iter().collect();
                    let after: String = chars[end..].iter().collect();
                    format!("{before}{}{after}", EXTREMES[extreme % EXTREMES.len()])
                }
                None => text.to_owned(),
            }
        }
        _ => format!("{head}{}", "<a>".repeat(len * 20)),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 500, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,200}") {
        parse_everything(&text);
    }

    #[test]
    fn structured_noise_never_panics(text in "[0-9eE.+\\- \\n,#%d<>/a-z:\\[\\]]{0,300}") {
        parse_everything(&text);
    }

    #[test]
    fn mutated_valid_files_never_panic(
        file in 0usize..11, kind in 0u8..5, at in 0.0f64..1.0, len in 0usize..40, extreme in 0usize..12, byte in 0u8..128,
    ) {
        let files = valid_files();
        let text = mutate(&files[file % files.len()], kind, at, len, extreme, byte);
        parse_everything(&text);
    }
}

#[test]
fn valid_files_still_parse() {
    let files = valid_files();
    assert!(parse_tracker_config(&files[0]).is_ok(), "cube.xml");
    assert!(parse_cao(&files[5]).is_ok(), "hex_prism.cao");
    assert!(parse_pose_text(&files[2]).is_ok(), "cube.0.pos");
    assert!(parse_yaml_pose(&files[7]).is_ok(), "YAML");
    assert!(parse_init_points_text(&files[8]).is_ok(), "init");
    assert!(Scenario::parse(&files[6]).is_ok(), "world_default.toml");
    assert!(LandmarkTarget::parse(&files[11], "paper_landmark.toml").is_ok(), "paper_landmark.toml");
}
