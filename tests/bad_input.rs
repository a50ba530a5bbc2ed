//! Every bad input of the reliability issue, through the binary: the exit status is non-zero
//! (not a signal, not a panic) and the message names the input and the allowed range.

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::{cube_frames, MBT};

fn mbt(file: &str) -> String {
    format!("{MBT}/{file}")
}

fn repo(file: &str) -> String {
    format!("{}/{file}", env!("CARGO_MANIFEST_DIR"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("cservo-bad-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).expect("dir");
    }
    std::fs::write(&path, text).expect("write");
    path.to_string_lossy().into_owned()
}

/// Runs `cservo ARGS` and checks that it fails cleanly with a message holding every `needle`.
/// An experiment file beside `world` (the campaign reads its world through one), with the
/// default experiment's desired pose.
fn experiment_for(world: &str) -> String {
    let path = Path::new(world).with_extension("experiment.toml");
    let text = format!("world = {world:?}\ndesired_c_m_o = [0.05, -0.02, 0.47, 0.0, -0.08, 1.44]\n");
    std::fs::write(&path, text).expect("experiment");
    path.to_string_lossy().into_owned()
}

fn fails_naming(args: &[&str], needles: &[&str]) {
    let output = Command::new(env!("CARGO_BIN_EXE_cservo")).args(args).output().expect("run cservo");
    let stderr = String::from_utf8_lossy(&output.stderr);
    let code = output.status.code();
    assert!(code.is_some(), "{args:?} ended on a signal: {:?}\n{stderr}", output.status);
    assert!(code != Some(0) && code != Some(101), "{args:?} exited {code:?} (0 or a panic)\n{stderr}");
    for needle in needles {
        assert!(stderr.contains(needle), "{args:?}: the message lacks `{needle}`:\n{stderr}");
    }
    assert!(stderr.len() < 2000, "{args:?}: message of {} bytes:\n{stderr}", stderr.len());
}

fn track(images: &str, camera: &str, init: &str, out: &Path, extra: &[&str]) -> Vec<String> {
    let mut args: Vec<String> =
        ["track", "--model", &mbt("cube.cao"), "--camera", camera, "--init", init, "--images", images]
            .iter()
            .map(|s| s.to_string())
            .collect();
    args.extend(["--out".to_owned(), out.to_string_lossy().into_owned()]);
    args.extend(extra.iter().map(|s| s.to_string()));
    args
}

fn strs(args: &[String]) -> Vec<&str> {
    args.iter().map(String::as_str).collect()
}

#[test]
fn tracker_xml_values_are_checked_before_visp() {
    let dir = scratch("tracker-xml");
    let images = cube_frames(&dir);
    let cube = std::fs::read_to_string(mbt("cube.xml")).expect("cube.xml");
    let cases = [
        ("<size>5</size>", "<size>65536</size>", vec!["<ecm><mask><size> = 65536", "3..=31"]),
        ("<size>5</size>", "<size>100000</size>", vec!["<ecm><mask><size> = 100000", "3..=31"]),
        ("<size>5</size>", "<size>-1</size>", vec!["<ecm><mask><size>", "`-1`"]),
        ("<nb_mask>180</nb_mask>", "<nb_mask>0</nb_mask>", vec!["<nb_mask> = 0", "1..=360"]),
        ("<tracking>7</tracking>", "<tracking>1000</tracking>", vec!["<range><tracking> = 1000", "1..=100"]),
        ("<step>4</step>", "<step>0</step>", vec!["<sample><step> = 0", "1..=1000"]),
        ("<step>4</step>", "<step>4.5</step>", vec!["<sample><step> = `4.5`", "not a whole number"]),
        (
            "<step>4</step>",
            "<stepp>4</stepp>",
            vec!["line ", "<stepp> is not an element ViSP reads in <conf><ecm><sample>", "<step>"],
        ),
        ("<step>4</step>", "<step>inf</step>", vec!["<sample><step>", "inf"]),
        ("<mu1>0.5</mu1>", "<mu1>abc</mu1>", vec!["<contrast><mu1> = `abc`", "[0, 1]"]),
        ("<mu2>0.5</mu2>", "<mu2>2</mu2>", vec!["<mu2> = 2", "[0, 1]"]),
        ("<edge_threshold>5000</edge_threshold>", "<edge_threshold>NaN</edge_threshold>", vec!["edge_threshold"]),
        ("<px>547.7367575</px>", "<px>1e-300</px>", vec!["px = 1e-300", "[1, 1e6]"]),
        ("<u0>338.7036994</u0>", "<u0>1e308</u0>", vec!["u0 = 1e308", "[-100000, 100000]"]),
        (
            "<angle_appear>65</angle_appear>",
            "<angle_appear>400</angle_appear>",
            vec!["<face><angle_appear> = 400", "[0, 90]"],
        ),
        ("<far_clipping>0.90</far_clipping>", "<far_clipping>0.05</far_clipping>", vec!["near_clipping", "not below"]),
        ("<fov_clipping>1</fov_clipping>", "<fov_clipping>2</fov_clipping>", vec!["fov_clipping", "0 or 1"]),
    ];
    for (k, (good, bad, needles)) in cases.iter().enumerate() {
        assert!(cube.contains(good), "{good}");
        let camera = write(&dir, &format!("bad{k}.xml"), &cube.replace(good, bad));
        let args = track(&images, &camera, &mbt("cube.0.pos"), &dir.join("out"), &[]);
        let mut needles = needles.clone();
        needles.push(&camera);
        fails_naming(&strs(&args), &needles);
    }
}

#[test]
fn deep_or_huge_xml_is_refused_before_parsing() {
    let dir = scratch("deep-xml");
    let images = cube_frames(&dir);
    let deep = write(&dir, "deep.xml", &format!("<root>{}{}</root>", "<a>".repeat(20_000), "</a>".repeat(20_000)));
    let args = track(&images, &deep, &mbt("cube.0.pos"), &dir.join("out"), &[]);
    fails_naming(&strs(&args), &["deep.xml", "nested", "64"]);
    let huge = write(&dir, "huge.xml", &format!("<conf><!-- {} --></conf>", "x".repeat(2 << 20)));
    let args = track(&images, &huge, &mbt("cube.0.pos"), &dir.join("out"), &[]);
    fails_naming(&strs(&args), &["huge.xml", "bytes"]);
    let dtd = write(&dir, "dtd.xml", "<!DOCTYPE conf [<!ENTITY a \"aaaa\">]><conf><camera>&a;</camera></conf>");
    let args = track(&images, &dtd, &mbt("cube.0.pos"), &dir.join("out"), &[]);
    fails_naming(&strs(&args), &["dtd.xml"]);
}

#[test]
fn image_patterns_and_streams_are_checked() {
    let dir = scratch("streams");
    let images = cube_frames(&dir);
    let out = dir.join("out");
    for (pattern, needle) in [
        ("x%65536d.pgm", "%0Nd"),
        ("x%065536d.pgm", "field width"),
        ("x%99999999999999999999999d.pgm", "%0Nd"),
        ("x%s.pgm", "conversion must be d"),
        ("a%d%d.pgm", "only one"),
        ("nothing.pgm", "no such image file"),
        ("missing.avi", "no such video"),
        ("camera:99999", "camera number"),
    ] {
        let args = track(pattern, &mbt("cube.xml"), &mbt("cube.0.pos"), &out, &[]);
        fails_naming(&strs(&args), &[pattern, needle]);
        let args =
            ["landmark", "--images", pattern, "--camera", &mbt("cube.xml"), "--out", out.to_str().unwrap_or(".")];
        fails_naming(&args, &[pattern, needle]);
    }
    // A camera that is not there fails at once (no hang).
    if !Path::new("/dev/video63").exists() {
        for device in ["/dev/video63", "camera:63"] {
            let args = track(device, &mbt("cube.xml"), &mbt("cube.0.pos"), &out, &[]);
            fails_naming(&strs(&args), &[device, "cannot open"]);
        }
    }
    // A gap in the pattern: frame 5 missing of 0..=19.
    let frames = dir.join("frames");
    std::fs::remove_file(frames.join("image0005.pgm")).expect("remove");
    let args = track(&images, &mbt("cube.xml"), &mbt("cube.0.pos"), &out, &[]);
    fails_naming(&strs(&args), &["frame 5", "image0005.pgm", "missing", "19 of the 20 frames"]);
    let args = track(&images, &mbt("cube.xml"), &mbt("cube.0.pos"), &out, &["--last", "40"]);
    fails_naming(&strs(&args), &["frame 5", "missing"]);
    let args = track(&images, &mbt("cube.xml"), &mbt("cube.0.pos"), &out, &["--first", "6", "--last", "40"]);
    fails_naming(&strs(&args), &["frame 20", "missing", "14 of the 35"]);
    let args = track(&images, &mbt("cube.xml"), &mbt("cube.0.pos"), &out, &["--first", "9", "--last", "3"]);
    fails_naming(&strs(&args), &["--last 3 is before --first 9"]);
    let args = track(&images, &mbt("cube.xml"), &mbt("cube.0.pos"), &out, &["--step", "0"]);
    fails_naming(&strs(&args), &["--step"]);
    // A frame of another size.
    let small = write(&dir, "frames/image0005.pgm", "P5\n20 10\n255\n");
    std::fs::write(&small, [b"P5\n20 10\n255\n".as_slice(), &[128u8; 200]].concat()).expect("small frame");
    let args = track(&images, &mbt("cube.xml"), &mbt("cube.0.pos"), &out, &[]);
    fails_naming(&strs(&args), &["frame 5", "image0005.pgm", "(20, 10)", "(640, 480)"]);
    // A folder with an image that is not one.
    let folder = dir.join("folder");
    std::fs::create_dir_all(&folder).expect("folder");
    std::fs::write(folder.join("a.png"), b"not a png").expect("bad png");
    let args = track(folder.to_str().unwrap_or("."), &mbt("cube.xml"), &mbt("cube.0.pos"), &out, &[]);
    fails_naming(&strs(&args), &["a.png", "cannot be read"]);
    // A file with a video extension that is not a video.
    let fake = write(&dir, "fake.avi", "not a video");
    let args = track(&fake, &mbt("cube.xml"), &mbt("cube.0.pos"), &out, &[]);
    fails_naming(&strs(&args), &["fake.avi"]);
}

#[test]
fn init_poses_are_checked() {
    let dir = scratch("init");
    let images = cube_frames(&dir);
    let out = dir.join("out");
    let cases = [
        ("turns.pos", "0 0 0.5 1e9 0 0\n", vec!["turns.pos", "1e9 rad", "2π"]),
        ("far.pos", "1e300 0 0.5 0 0 0\n", vec!["far.pos", "tx = 1e300"]),
        ("short.pos", "0 0 0.5\n", vec!["short.pos", "found 3"]),
        (
            "shear.yml",
            "rows: 4\ncols: 4\ndata:\n  - [1, 0.5, 0, 0]\n  - [0, 1, 0, 0]\n  - [0, 0, 1, 0.5]\n  - [0, 0, 0, 1]\n",
            vec!["shear.yml", "not a rotation"],
        ),
        ("shape.yaml", "rows: 3\ncols: 3\ndata:\n  - [1, 0, 0]\n", vec!["shape.yaml", "rows: 3"]),
        (
            "click.init",
            "4\n0 0 0\n0 0 0.084\n-0.084 0 0.084\n-0.084 0.084 0.084\n",
            vec!["click.init", "initClick", "v u"],
        ),
        ("count.init", "1e18\n", vec!["count.init", "4..=100000"]),
        ("unequal.init", "4\n0 0 0\n0 0 1\n1 0 1\n1 1 1\n5\n", vec!["unequal.init", "5 2D points for 4"]),
    ];
    for (name, text, needles) in cases {
        let init = write(&dir, name, text);
        let args = track(&images, &mbt("cube.xml"), &init, &out, &[]);
        fails_naming(&strs(&args), &needles);
    }
    for bad in ["NaN", "inf", "0", "-3", "1000"] {
        let args = track(&images, &mbt("cube.xml"), &mbt("cube.0.pos"), &out, &["--max-projection-error", bad]);
        fails_naming(&strs(&args), &["--max-projection-error", "(0, 90]"]);
    }
}

#[test]
fn models_and_scenarios_are_bounded() {
    let dir = scratch("scenario");
    let world = std::fs::read_to_string(repo("data/scenarios/world_default.toml")).expect("world");
    let model = repo("data/models/hex_prism.cao");
    let world = world.replace("../models/hex_prism.cao", &model);
    let out = dir.join("out");
    let out = out.to_str().unwrap_or(".");
    let cases = [
        ("width = 640", "width = 100000", vec!["eye_in_hand.width", "100000", "16..=8192"]),
        ("width = 640", "width = 4000000000", vec!["eye_in_hand.width", "4000000000"]),
        ("height = 480", "height = 8", vec!["eye_in_hand.height", "16..=8192"]),
        ("dot_columns = 6", "dot_columns = 4000000000", vec!["landmark.layout.dot_columns", "1..=100"]),
        ("tag_id = 3", "tag_id = 4000", vec!["landmark.layout.tag_id", "0..=586"]),
        ("u0 = 325.0", "u0 = 1e308", vec!["eye_in_hand.u0", "1e308"]),
        ("px = 800.0", "px = 1e-300", vec!["eye_in_hand.px", "1e-300"]),
        ("dot_spacing = 0.025", "dot_spacing = 1e300", vec!["dot_spacing", "1e300"]),
        (
            "f_m_o = [-0.016, -0.204, 0.587, 0.0, 0.0, 0.3]",
            "f_m_o = [-0.016, -0.204, 0.587, 0.0, 0.0, 1e9]",
            vec!["object.f_m_o", "2π"],
        ),
        (
            "calibration_error = [4.0, -3.0, 2.0, 1.0, -0.5, 1.5]",
            "calibration_error = [4e9, -3.0, 2.0, 1.0, -0.5, 1.5]",
            vec!["landmark.calibration_error", "4e9 mm"],
        ),
        ("noise_sigma = 0.0", "noise_sigma = 1e9", vec!["render.noise_sigma", "[0, 255]"]),
    ];
    for (k, (good, bad, needles)) in cases.iter().enumerate() {
        assert!(world.contains(good), "{good}");
        let scenario = write(&dir, &format!("s{k}.toml"), &world.replacen(good, bad, 1));
        let mut needles = needles.clone();
        needles.push(&scenario);
        fails_naming(&["campaign", "--poses", "2", "--scenario", &experiment_for(&scenario), "--out", out], &needles);
    }
    for (name, cao, needle) in [
        ("p15.cao", "V1\n1e15\n0 0 0\n", "number of points 1e15 is outside the allowed range 0..=100000"),
        ("p18.cao", "V1\n1e18\n", "number of points 1e18"),
        ("faces.cao", "V1\n3\n0 0 0\n1 0 0\n0 1 0\n0\n0\n1e12\n", "number of faces 1e12"),
        ("face.cao", "V1\n3\n0 0 0\n1 0 0\n0 1 0\n0\n0\n1\n1e9 0 1 2\n", "face size 1e9"),
    ] {
        let cao = write(&dir, name, cao);
        let scenario = write(&dir, &format!("{name}.toml"), &world.replace(&model, &cao));
        fails_naming(
            &["campaign", "--poses", "2", "--scenario", &experiment_for(&scenario), "--out", out],
            &[name, needle],
        );
    }
    // A broken tracker XML beside the model: refused before any run, with its cause.
    let models = dir.join("models");
    std::fs::create_dir_all(&models).expect("models");
    std::fs::copy(&model, models.join("hex_prism.cao")).expect("model");
    let xml = std::fs::read_to_string(repo("data/models/hex_prism.xml")).expect("xml");
    write(&models, "hex_prism.xml", &xml.replace("<nb_mask>180</nb_mask>", "<nb_mask>0</nb_mask>"));
    let scenario = experiment_for(&write(
        &dir,
        "beside.toml",
        &world.replace(&model, &models.join("hex_prism.cao").to_string_lossy()),
    ));
    for perception in ["images", "ideal"] {
        fails_naming(
            &["campaign", "--poses", "2", "--perception", perception, "--scenario", &scenario, "--out", out],
            &["hex_prism.xml", "<nb_mask> = 0", "1..=360"],
        );
    }
}

#[test]
fn command_line_values_are_blamed_on_their_option() {
    let dir = scratch("options");
    let out = dir.join("out");
    let out = out.to_str().unwrap_or(".");
    let scenario = repo("data/scenarios/world_default.toml");
    for poses in ["18446744073709551615", "1001", "0", "1"] {
        fails_naming(&["campaign", "--poses", poses, "--out", out], &["--poses", "2..=1000"]);
    }
    let world = std::fs::read_to_string(&scenario).expect("world");
    let model = repo("data/models/hex_prism.cao");
    let world = world.replace("../models/hex_prism.cao", &model);
    for (name, text, needles) in [
        ("header.csv", "x,y,z,a,b,c\n0,0,0.5,3.14,0,0\n0,0,0.6,3.14,0,0\n", vec!["header.csv", "line 1", "`x`"]),
        ("turns.csv", "0 0 0.5 3.14 0 0\n0 0 0.6 1e9 0 0\n", vec!["turns.csv", "line 2", "2π"]),
        ("one.csv", "tx ty tz tux tuy tuz\n0 0 0.5 3.14 0 0\n", vec!["one.csv", "at least 2 poses, found 1"]),
    ] {
        let poses = write(&dir, name, text);
        let scenario = experiment_for(&write(&dir, "world.toml", &world));
        fails_naming(&["campaign", "--poses-file", &poses, "--scenario", &scenario, "--out", out], &needles);
    }
    for noise in ["-1", "NaN", "1e9"] {
        fails_naming(
            &["experiment", "--case", "0", &format!("--noise={noise}"), "--out", out],
            &["--noise", "[0, 255]"],
        );
    }
    for (size, needle) in [("1e308,1e308", "1e308 mm"), ("10,1e9", "1e9°"), ("-1,2", "non-negative"), ("10", "MM,DEG")]
    {
        fails_naming(
            &["experiment", "--case", "0", "--calibration-error", size, "--out", out],
            &["--calibration-error", needle],
        );
    }
}

#[test]
fn images_too_small_for_the_tag_detector_are_refused() {
    let dir = scratch("tiny");
    // libapriltag reads out of bounds below one 4-pixel tile of the decimated image on a side
    // (segfaults below 3 rows); a target with dots looks for its tag at half resolution, so
    // 8 pixels: a 7 × 7 image is refused too.
    for (width, height) in [(1u32, 1u32), (2, 2), (3, 3), (7, 7), (640, 2), (1, 480)] {
        let frames = dir.join(format!("frames{width}x{height}"));
        std::fs::create_dir_all(&frames).expect("frames");
        let header = format!("P5\n{width} {height}\n255\n");
        let pixels = vec![128u8; (width * height) as usize];
        std::fs::write(frames.join("a.pgm"), [header.as_bytes(), &pixels].concat()).expect("frame");
        let out = dir.join(format!("out{width}x{height}"));
        fails_naming(
            &[
                "landmark",
                "--images",
                frames.to_str().unwrap_or("."),
                "--camera",
                &mbt("cube.xml"),
                "--scenario",
                &repo("data/scenarios/world_default.toml"),
                "--out",
                out.to_str().unwrap_or("."),
            ],
            &["a.pgm", &format!("{width}x{height}"), "8..=32767", "quad_decimate 2"],
        );
    }
}

/// Runs `command` and checks that it fails cleanly (no signal, no panic) naming every `needle`.
fn command_fails_naming(command: &mut Command, needles: &[&str]) {
    let output = command.output().expect("run cservo");
    let stderr = String::from_utf8_lossy(&output.stderr);
    let code = output.status.code();
    assert!(code.is_some_and(|c| c != 0 && c != 101), "{command:?} exited {:?}\n{stderr}", output.status);
    for needle in needles {
        assert!(stderr.contains(needle), "{command:?}: the message lacks `{needle}`:\n{stderr}");
    }
}

/// The third round: numbers vpPose's SVD cannot take, a model face ViSP crashes on, threads
/// past any use, Slurm arrays that are not one, files of the wrong kind: each a clean error.
#[test]
fn visp_numerics_models_threads_slurm_and_file_kinds_fail_cleanly() {
    let dir = scratch("third");
    let images = cube_frames(&dir);
    let out = dir.join("out");
    let pixels = "4\n100 100\n100 200\n200 200\n200 100\n";
    for (name, text, needles) in [
        (
            "huge3d.init",
            format!("4\n0 0 0\n1e50 0 0\n1e50 1e50 0\n0 1e50 0\n{pixels}"),
            vec!["line 3", "1e50", "±1000 m"],
        ),
        (
            "huge2d.init",
            "4\n0 0 0\n0.1 0 0\n0.1 0.1 0\n0 0.1 0\n4\n1e150 100\n100 200\n200 200\n200 100\n".into(),
            vec!["line 7", "1e150", "px"],
        ),
    ] {
        let init = write(&dir, name, &text);
        fails_naming(&strs(&track(&images, &mbt("cube.xml"), &init, &out, &[])), &[&[name][..], &needles].concat());
    }
    // A face of 0 points (ViSP's loadCAOModel segfaults on it), in track.
    let cube = std::fs::read_to_string(mbt("cube.cao")).expect("ViSP's cube");
    let model = write(&dir, "f0.cao", &cube.replacen("4 0 4 5 1", "0", 1));
    let mut args = track(&images, &mbt("cube.xml"), &mbt("cube.0.pos"), &out, &[]);
    args[2] = model;
    fails_naming(&strs(&args), &["f0.cao", "face 0 has 0 points"]);
    let out = out.to_string_lossy().into_owned();
    fails_naming(&["campaign", "--poses", "3", "--threads", "3000", "--out", &out], &["--threads", "1..=256"]);
    let campaign = || {
        let mut command = Command::new(env!("CARGO_BIN_EXE_cservo"));
        command.args(["campaign", "--poses", "3", "--out", &out]);
        command
    };
    for (vars, needle) in [
        (vec![("SLURM_ARRAY_TASK_ID", "garbage"), ("SLURM_ARRAY_TASK_COUNT", "4")], "SLURM_ARRAY_TASK_ID=`garbage`"),
        (vec![("SLURM_ARRAY_TASK_ID", "2")], "SLURM_ARRAY_TASK_COUNT is not"),
        (vec![("SLURM_ARRAY_TASK_ID", "1"), ("SLURM_ARRAY_TASK_COUNT", "x")], "SLURM_ARRAY_TASK_COUNT=`x`"),
    ] {
        command_fails_naming(campaign().envs(vars), &[needle]);
    }
    // Wrong kinds of file: what was given and what the option wants.
    let world = repo("data/scenarios/world_default.toml");
    let toy = repo("data/scenarios/toy_fig5.toml");
    let experiment = repo("data/scenarios/experiment_default.toml");
    for command in ["campaign", "experiment", "compare", "bench"] {
        fails_naming(
            &[command, "--scenario", &world, "--out", &out],
            &["this is a world file", "not an experiment file"],
        );
    }
    fails_naming(
        &["experiment", "--scenario", &toy, "--out", &out],
        &["this is a toy scenario", "not an experiment file"],
    );
    fails_naming(
        &["toy", "--scenario", &experiment, "--out", &out],
        &["this is an experiment file", "not a toy scenario"],
    );
    let text = std::fs::read_to_string(&world).expect("world");
    let nope = write(&dir, "nope/world.toml", &text.replace("../models/hex_prism.cao", "../models/nope.cao"));
    fails_naming(
        &["campaign", "--scenario", &experiment_for(&nope), "--out", &out],
        &["world.toml: field `object.model`", "nope.cao"],
    );
}

/// `--force` replaces an earlier output, never an input of the same command inside it.
#[test]
fn force_never_deletes_an_input() {
    let dir = scratch("force-inputs");
    let out = dir.join("o");
    std::fs::create_dir_all(&out).expect("out");
    std::fs::write(out.join(".cservo-run"), "written by cservo\n").expect("marker");
    let images = cube_frames(&out);
    let args = track(&images, &mbt("cube.xml"), &mbt("cube.0.pos"), &out, &["--force"]);
    fails_naming(&strs(&args), &["holds an input of this command (--images", "give another --out"]);
    assert!(out.join("frames/image0000.pgm").is_file(), "the frames are kept");
    let shard = dir.join("shard");
    let shard = shard.to_string_lossy().into_owned();
    let run = Command::new(env!("CARGO_BIN_EXE_cservo")).args(["campaign", "--poses", "2", "--out", &shard]).output();
    assert!(run.expect("campaign").status.success());
    fails_naming(
        &["campaign", "merge", &shard, "--out", &shard, "--force"],
        &["holds an input of this command (shard"],
    );
    let poses = format!("{shard}/poses.csv");
    fails_naming(
        &["campaign", "--poses-file", &poses, "--out", &shard, "--force"],
        &["holds an input of this command (--poses-file"],
    );
    assert!(Path::new(&shard).join("runs.csv").is_file() && Path::new(&poses).is_file());
    assert!(out.join("frames/image0000.pgm").is_file());
}

/// Worker threads that cannot be started (address space bounded to 1 GB) end the campaign with
/// an error naming the thread, never a panic; ViSP's "No solution..." (vpAfma6's inverse
/// kinematics on a pose out of the gantry's reach) does not reach the terminal.
#[test]
fn failed_spawns_and_visp_chatter_stay_inside() {
    let dir = scratch("spawn");
    let out = dir.join("out").display().to_string();
    let output = Command::new("bash")
        .arg("-c")
        .arg("ulimit -v 1000000; exec \"$0\" campaign --poses 30 --threads 256 --out \"$1\"")
        .arg(env!("CARGO_BIN_EXE_cservo"))
        .arg(&out)
        .output()
        .expect("bash runs cservo");
    let stderr = String::from_utf8_lossy(&output.stderr);
    match output.status.code() {
        Some(0) => {}
        Some(1) => assert!(stderr.contains("cannot start worker thread") && stderr.contains("--threads"), "{stderr}"),
        code => panic!("exit {code:?}: {stderr}"),
    }
    let far = write(&dir, "far.csv", "0 0 5 3.14 0 0\n0 0 6 3.14 0 0\n");
    let out = dir.join("far").display().to_string();
    let output = Command::new(env!("CARGO_BIN_EXE_cservo"))
        .args(["campaign", "--law", "case3", "--poses-file", &far, "--out", &out])
        .output()
        .expect("cservo");
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let printed = format!("{}{}", String::from_utf8_lossy(&output.stdout), String::from_utf8_lossy(&output.stderr));
    assert!(!printed.contains("No solution"), "{printed}");
    let runs = std::fs::read_to_string(dir.join("far/runs.csv")).expect("runs.csv");
    assert!(runs.lines().skip(1).all(|row| row.contains(",outside_workspace,")), "{runs}");
}
