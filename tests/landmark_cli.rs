//! `cservo landmark`: per-frame poses and dots in CSV on a rendered eye-to-hand stream, the
//! default target carried by the binary (run from another folder), a tag alone on ViSP's own
//! AprilTag image, what a lost frame says, the `--out` policy, overlays and signals.

use constrained_servo::geometry::Pose;
use constrained_servo::render::scene::SceneRenderer;
use constrained_servo::world::robot::Robot;
use constrained_servo::world::scene::Scene;
use nalgebra::{Translation3, UnitQuaternion};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const APRILTAG: &str = "/usr/share/visp-images-data/ViSP-images/AprilTag/AprilTag.pgm";

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("cservo_landmark_cli_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn camera_xml(path: &Path, px: f64, py: f64, u0: f64, v0: f64) {
    let xml = format!(
        "<?xml version=\"1.0\"?><root><camera><name>eye_to_hand</name><image_width>640</image_width>\
         <image_height>480</image_height><model><type>perspectiveProjWithoutDistortion</type><px>{px}</px>\
         <py>{py}</py><u0>{u0}</u0><v0>{v0}</v0></model></camera></root>"
    );
    std::fs::write(path, xml).expect("camera xml");
}

/// Renders `frames` eye-to-hand images of a world, the camera moving 3 mm a frame; returns the
/// scene, the camera file and the true c2Mo2 of each frame.
fn rendered_stream(world: &str, dir: &Path, frames: usize) -> (Scene, PathBuf, Vec<Pose>) {
    let (scenario, scene) = Scene::load(Path::new(world)).expect("scenario");
    let robot = Robot::new(scenario.q_start(), scenario.robot_settings()).expect("robot");
    let mut renderer = SceneRenderer::new(&scene, scenario.render).expect("renderer");
    let images = dir.join("images");
    std::fs::create_dir_all(&images).expect("images dir");
    let f_m_c0 = robot.f_m_c().expect("fMc");
    let mut truth = Vec::new();
    for k in 0..frames {
        let shift = Pose::from_parts(Translation3::new(0.0, 0.003 * k as f64, 0.0), UnitQuaternion::identity());
        let image = renderer.render_eye_to_hand(&(shift * f_m_c0)).expect("render");
        image.write(&images.join(format!("frame{k:04}.png"))).expect("write");
        truth.push(scene.c2_m_o2(&(shift * f_m_c0)));
    }
    let c = scene.eye_to_hand.intrinsics;
    let camera = dir.join("camera.xml");
    camera_xml(&camera, c.px, c.py, c.u0, c.v0);
    (scene, camera, truth)
}

fn cservo(args: &[&std::ffi::OsStr], cwd: Option<&Path>) -> Output {
    let mut command = Command::new(env!("CARGO_BIN_EXE_cservo"));
    command.arg("landmark").args(args);
    if let Some(dir) = cwd {
        command.current_dir(dir);
    }
    command.output().expect("cservo runs")
}

fn os<S: AsRef<std::ffi::OsStr> + ?Sized>(s: &S) -> &std::ffi::OsStr {
    s.as_ref()
}

/// Rows of `landmark.csv`, header checked.
fn pose_rows(out: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(out.join("landmark.csv")).expect("landmark.csv");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("frame,tx,ty,tz,tux,tuy,tuz,rms_px,from_tag,status,reason"));
    lines.map(split_csv).collect()
}

/// One CSV line into fields (a quoted field may hold commas and doubled quotes).
fn split_csv(line: &str) -> Vec<String> {
    let (mut fields, mut field, mut quoted) = (Vec::new(), String::new(), false);
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                field.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => fields.push(std::mem::take(&mut field)),
            _ => field.push(c),
        }
    }
    fields.push(field);
    fields
}

fn translation(row: &[String]) -> nalgebra::Vector3<f64> {
    let v: Vec<f64> = row[1..4].iter().map(|v| v.parse().expect("number")).collect();
    nalgebra::Vector3::new(v[0], v[1], v[2])
}

fn summary(out: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary.json")).expect("JSON")
}

#[test]
fn landmark_command_writes_poses_and_dots() {
    let dir = scratch("scenario");
    let frames = 5;
    let (scene, camera, truth) = rendered_stream("data/scenarios/world_default.toml", &dir, frames);
    let out = dir.join("out");
    let images = dir.join("images/frame%04d.png");
    let scenario = "data/scenarios/world_default.toml";
    let args = [os("--images"), images.as_os_str(), os("--camera"), camera.as_os_str()];
    let run = cservo(&[&args[..], &[os("--scenario"), os(scenario), os("--out"), out.as_os_str()]].concat(), None);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let rows = pose_rows(&out);
    assert_eq!(rows.len(), frames);
    assert!(rows.iter().all(|r| r[9] == "ok" && r[10].is_empty()), "{rows:?}");
    assert!(rows[0][8] == "true" && rows[1][8] == "false", "{rows:?}");
    let dots = std::fs::read_to_string(out.join("dots.csv")).expect("dots.csv");
    assert_eq!(dots.lines().count(), 1 + scene.landmark.dots().len() * frames);
    // The first pose agrees with the truth within 3 mm.
    let error = (translation(&rows[0]) - truth[0].translation.vector).norm();
    assert!(error < 3e-3, "{error}");
    let summary = summary(&out);
    assert_eq!((summary["status"].as_str(), summary["frames"].as_u64()), (Some("completed"), Some(frames as u64)));
    assert_eq!(summary["frames_lost"].as_u64(), Some(0));
    assert_eq!(summary["target"]["dots"]["diameter"].as_f64(), Some(2.0 * scene.landmark.dot_radius));

    // The same folder again: refused without --force, replaced with it.
    let again = [&args[..], &[os("--scenario"), os(scenario), os("--out"), out.as_os_str()]].concat();
    let refused = cservo(&again, None);
    assert_eq!(refused.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--force"));
    let forced = cservo(&[&again[..], &[os("--force")]].concat(), None);
    assert!(forced.status.success(), "{}", String::from_utf8_lossy(&forced.stderr));
    let _ = std::fs::remove_dir_all(&dir);
}

/// No `--target`: the experiment's landmark, carried by the binary, run from a folder that holds
/// no `data/`; the same poses as with the experiment's scenario.
#[test]
fn the_default_target_is_the_experiments_landmark_from_any_folder() {
    let dir = scratch("default");
    let world = concat!(env!("CARGO_MANIFEST_DIR"), "/data/scenarios/paper_world.toml");
    let frames = 3;
    let (_, camera, truth) = rendered_stream(world, &dir, frames);
    let images = dir.join("images");
    let elsewhere = scratch("default_cwd");
    let args = [os("--images"), images.as_os_str(), os("--camera"), camera.as_os_str()];
    let default_out = dir.join("default");
    let run = cservo(&[&args[..], &[os("--out"), default_out.as_os_str()]].concat(), Some(&elsewhere));
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let scenario_out = dir.join("scenario");
    let run =
        cservo(&[&args[..], &[os("--scenario"), os(world), os("--out"), scenario_out.as_os_str()]].concat(), None);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let (default, scenario) = (pose_rows(&default_out), pose_rows(&scenario_out));
    assert_eq!(default.len(), frames);
    assert_eq!(default, scenario, "the default target and paper_world.toml's layout differ");
    for (row, truth) in default.iter().zip(&truth) {
        assert_eq!(row[9], "ok", "{row:?}");
        let error = (translation(row) - truth.translation.vector).norm();
        assert!(error < 3e-3, "{error}");
    }
    assert_eq!(summary(&default_out)["target"]["dots"]["columns"].as_u64(), Some(6));
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&elsewhere);
}

/// ViSP's own AprilTag image (its regression test's camera): a target of one tag alone gives the
/// tag's pose, with an overlay; a tag not in the image is said not found, with the ids found.
#[test]
fn a_tag_alone_is_localized_on_visps_apriltag_image() {
    let dir = scratch("visp");
    let images = dir.join("images");
    std::fs::create_dir_all(&images).expect("dir");
    std::fs::copy(APRILTAG, images.join("AprilTag.pgm")).expect("ViSP's AprilTag image (visp-images-data)");
    let camera = dir.join("camera.xml");
    camera_xml(&camera, 615.1674805, 615.1675415, 312.1889954, 243.4373779);
    let target = |id: u32| {
        let path = dir.join(format!("tag{id}.toml"));
        std::fs::write(&path, format!("[tag]\nfamily = \"tag36h11\"\nid = {id}\nsize = 0.053\n")).expect("target");
        path
    };
    let out = dir.join("tag8");
    let tag8 = target(8);
    let args = [os("--images"), images.as_os_str(), os("--camera"), camera.as_os_str()];
    let run = cservo(
        &[&args[..], &[os("--target"), tag8.as_os_str(), os("--out"), out.as_os_str(), os("--overlay")]].concat(),
        None,
    );
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let rows = pose_rows(&out);
    assert_eq!(rows.len(), 1);
    assert_eq!(rows[0][9], "ok", "{rows:?}");
    // ViSP's ground truth for tag 8 (AprilTag/ground_truth_pose.txt), to its own 5 mm.
    let visp = nalgebra::Vector3::new(-0.02337223475, -0.1727708343, 0.5605219405);
    let error = translation(&rows[0]) - visp;
    assert!(error.amax() < 5e-3, "{error:?}");
    let overlay = std::fs::metadata(out.join("overlay/frame_0000.png")).expect("overlay");
    assert!(overlay.len() > 10_000);
    // With --tag-frame visp, the rotation is ViSP's too (its θu 2.1629 0.9604 -0.3543), to 3°;
    // ours is 180° from it.
    let visp_rotation = |row: &[String]| {
        let v: Vec<f64> = row[4..7].iter().map(|t| t.parse().expect("θu")).collect();
        nalgebra::UnitQuaternion::from_scaled_axis(nalgebra::Vector3::new(v[0], v[1], v[2]))
    };
    let truth =
        nalgebra::UnitQuaternion::from_scaled_axis(nalgebra::Vector3::new(2.162893372, 0.9603661689, -0.3542513573));
    let ours = visp_rotation(&rows[0]).angle_to(&truth).to_degrees();
    assert!((ours - 180.0).abs() < 3.0, "ours {ours}° from ViSP's");
    let out = dir.join("tag8-visp");
    let run = cservo(
        &[&args[..], &[os("--target"), tag8.as_os_str(), os("--tag-frame"), os("visp"), os("--out"), out.as_os_str()]]
            .concat(),
        None,
    );
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let visp_rows = pose_rows(&out);
    let gap = visp_rotation(&visp_rows[0]).angle_to(&truth).to_degrees();
    assert!(gap < 3.0, "--tag-frame visp: {gap}° from ViSP's ground truth");
    assert!((translation(&visp_rows[0]) - visp).amax() < 5e-3);

    let out = dir.join("tag5");
    let tag5 = target(5);
    let run = cservo(&[&args[..], &[os("--target"), tag5.as_os_str(), os("--out"), out.as_os_str()]].concat(), None);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let expected = "tag 5 of tag36h11 not found (found: ids 8 9 10 11 12 13 14 15 16 17 18 19)";
    let rows = pose_rows(&out);
    assert_eq!((rows[0][9].as_str(), rows[0][10].as_str()), ("lost", expected));
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(stdout.contains(&format!("frame 0: lost: {expected}")), "{stdout}");
    assert_eq!(summary(&out)["lost_reasons"][expected].as_u64(), Some(1));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A wrong target is refused before anything is written, with the field and the allowed values.
#[test]
fn a_wrong_target_names_its_field() {
    let dir = scratch("wrong");
    let images = dir.join("images");
    std::fs::create_dir_all(&images).expect("dir");
    std::fs::copy(APRILTAG, images.join("AprilTag.pgm")).expect("ViSP's AprilTag image");
    let camera = dir.join("camera.xml");
    camera_xml(&camera, 600.0, 600.0, 320.0, 240.0);
    let cases = [
        ("[tag]\nfamily = \"tag36h11\"\nid = 587\nsize = 0.05\n", "field `tag.id`: 587 is outside the tag36h11 ids 0..=586"),
        ("[tag]\nfamily = \"tag99h1\"\nid = 1\nsize = 0.05\n", "tag36h11"),
        (
            "[tag]\nfamily = \"tag16h5\"\nid = 1\nsize = 0.05\n[dots]\ncolumns = 1\nrows = 4\nspacing = 0.02\ndiameter = 0.01\n",
            "field `dots.columns`: 1 is outside the allowed range 2..=100",
        ),
    ];
    for (k, (text, message)) in cases.iter().enumerate() {
        let path = dir.join(format!("target{k}.toml"));
        std::fs::write(&path, text).expect("target");
        let out = dir.join(format!("out{k}"));
        let run = cservo(
            &[
                os("--images"),
                images.as_os_str(),
                os("--camera"),
                camera.as_os_str(),
                os("--target"),
                path.as_os_str(),
                os("--out"),
                out.as_os_str(),
            ],
            None,
        );
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(1), "{stderr}");
        assert!(stderr.contains(message) && stderr.contains(&path.display().to_string()), "{stderr}");
        assert!(!out.exists(), "nothing is written for a wrong target");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// SIGINT or SIGTERM during a long stream: exit 130 or 143, every row written whole, the
/// summary says which signal.
#[test]
fn signals_stop_the_run_with_the_rows_kept() {
    let dir = scratch("signals");
    let images = dir.join("images");
    std::fs::create_dir_all(&images).expect("dir");
    for k in 0..2000 {
        std::os::unix::fs::symlink(APRILTAG, images.join(format!("frame{k:04}.pgm"))).expect("link");
    }
    let camera = dir.join("camera.xml");
    camera_xml(&camera, 615.1674805, 615.1675415, 312.1889954, 243.4373779);
    let target = dir.join("tag.toml");
    std::fs::write(&target, "[tag]\nfamily = \"tag36h11\"\nid = 12\nsize = 0.053\n").expect("target");
    for (signal, code) in [("INT", 130), ("TERM", 143)] {
        let out = dir.join(signal);
        let mut child = Command::new(env!("CARGO_BIN_EXE_cservo"))
            .args(["landmark", "--images"])
            .arg(&images)
            .arg("--camera")
            .arg(&camera)
            .arg("--target")
            .arg(&target)
            .arg("--out")
            .arg(&out)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("cservo starts");
        let start = Instant::now();
        let rows = || std::fs::read_to_string(out.join("landmark.csv")).map_or(0, |t| t.lines().count());
        while rows() < 4 {
            assert!(start.elapsed() < Duration::from_secs(60), "no rows within a minute");
            std::thread::sleep(Duration::from_millis(20));
        }
        let sent = Command::new("kill").arg(format!("-{signal}")).arg(child.id().to_string()).status().expect("kill");
        assert!(sent.success());
        let status = child.wait().expect("wait");
        assert_eq!(status.code(), Some(code), "SIG{signal}");
        let rows = pose_rows(&out);
        assert!(rows.len() >= 3 && rows.len() < 2000, "{} rows", rows.len());
        assert!(rows.iter().all(|r| r.len() == 11 && r[9] == "ok"), "a row not whole");
        let summary = summary(&out);
        assert_eq!(summary["status"].as_str(), Some("interrupted"));
        assert_eq!(summary["detail"].as_str(), Some(format!("SIG{signal}").as_str()));
        assert_eq!(summary["frames"].as_u64(), Some(rows.len() as u64));
    }
    let _ = std::fs::remove_dir_all(&dir);
}
