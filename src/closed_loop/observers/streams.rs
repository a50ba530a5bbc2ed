//! The raw camera streams of a run, written so that `cservo track` and `cservo landmark` can
//! replay them: every iteration's two rendered images as lossless PGM, both cameras as ViSP
//! camera XML, the model and its tracker settings, the initial pose, and per frame the true
//! poses and the poses the loop measured (all in `docs/formats.md`, "experiment --save-streams").

use super::super::run::{Ending, Observer, Step, Truth};
use super::super::{LoopError, Perception};
use crate::camera::Intrinsics;
use crate::geometry::{pose_to_vector, Pose};
use crate::perception::landmark_target::LandmarkTarget;
use crate::perception::measurement::{Lost, Measurement};
use crate::perception::model_tracking::TrackingHealth;
use crate::record::{csv_text, write_whole, RecordError, RowFile};
use crate::world::scenario::CameraModel;
use crate::world::scene::Scene;
use std::path::{Path, PathBuf};

/// Header of the true-pose files (`frame` = iteration, `time_s`, the pose as tx ty tz θu).
pub const TRUTH_HEADER: &str = "frame,time_s,tx,ty,tz,tux,tuy,tuz";
/// Header of the measured-pose files.
pub const MEASURED_HEADER: &str = "frame,tx,ty,tz,tux,tuy,tuz,status,reason";

/// The four per-frame files, each row written whole as it comes.
struct Tables {
    eye_in_hand_truth: RowFile,
    eye_to_hand_truth: RowFile,
    eye_in_hand_measured: RowFile,
    eye_to_hand_measured: RowFile,
}

/// What the loop's trackers were set to, for the commands of `replay.sh`.
pub struct Replay {
    pub health: TrackingHealth,
    /// The landmark's RMS bound in the loop (the command's default is stricter).
    pub landmark_max_rms_px: f64,
}

impl Replay {
    /// `replay.sh`: `cservo track` and `cservo landmark` on the streams, with the loop's settings
    /// and only the folder's own files.
    fn script(&self) -> String {
        let h = &self.health;
        format!(
            "#!/bin/sh\n# Replays this folder's streams (CSERVO: the binary, cservo by default; \
             the results go to replay/).\nset -e\ncd \"$(dirname \"$0\")\"\n\
             \"${{CSERVO:-cservo}}\" track --images 'eye_in_hand/%05d.pgm' --model model.cao --camera eye_in_hand.xml \\\n  \
             --init eye_in_hand.pos --truth eye_in_hand_truth.csv --max-projection-error {} --min-edge-features {} \\\n  \
             --max-outside-fraction {} --refresh-every {} --quiet --force --out replay/track\n\
             \"${{CSERVO:-cservo}}\" landmark --images 'eye_to_hand/%05d.pgm' --camera eye_to_hand.xml \\\n  \
             --target landmark.toml --max-rms-px {} --force --out replay/landmark\n",
            h.max_projection_error_deg,
            h.min_edge_features,
            h.max_outside_fraction,
            h.refresh_every,
            self.landmark_max_rms_px
        )
    }
}

pub struct Streams {
    dir: PathBuf,
    scene: Scene,
    /// The case localizes the landmark (cases 2 and 3); otherwise its measured rows say so.
    landmark_used: bool,
    tables: Tables,
    /// The truth of the iteration being run (set before perception).
    truth: Option<(usize, f64, Pose, Pose)>,
}

fn io(path: &Path, e: impl std::fmt::Display) -> LoopError {
    LoopError::setup(format!("--save-streams {}: {e}", path.display()))
}

/// A whole file's error (it names its path).
fn whole_error(e: RecordError) -> LoopError {
    LoopError::setup(format!("--save-streams {e}"))
}

impl Streams {
    /// Creates `dir` with the camera files, a copy of `model` (and of its tracker XML beside
    /// it, when there is one), the landmark's target file, `replay.sh` and the headers of the
    /// per-frame files: everything the replay reads.
    pub fn create(
        dir: &Path,
        scene: &Scene,
        model: &Path,
        landmark_used: bool,
        replay: &Replay,
    ) -> Result<Self, LoopError> {
        for sub in ["eye_in_hand", "eye_to_hand"] {
            std::fs::create_dir_all(dir.join(sub)).map_err(|e| io(&dir.join(sub), e))?;
        }
        for (name, camera) in [("eye_in_hand", &scene.eye_in_hand), ("eye_to_hand", &scene.eye_to_hand)] {
            let path = dir.join(format!("{name}.xml"));
            write_whole(&path, &camera_xml(name, camera)).map_err(whole_error)?;
        }
        let copy = |from: &Path, to: &str| std::fs::copy(from, dir.join(to)).map_err(|e| io(from, e)).map(|_| ());
        copy(model, "model.cao")?;
        let settings = model.with_extension("xml");
        if settings.is_file() {
            copy(&settings, "model.xml")?;
        }
        let target = toml::to_string(&LandmarkTarget::from_layout(&scene.landmark))
            .map_err(|e| io(&dir.join("landmark.toml"), e))?;
        write_whole(&dir.join("landmark.toml"), &target).map_err(whole_error)?;
        let script = dir.join("replay.sh");
        write_whole(&script, &replay.script()).map_err(whole_error)?;
        let table = |name: &str, header: &str| -> Result<RowFile, LoopError> {
            let path = dir.join(name);
            RowFile::create(&path, Some(header)).map_err(|e| io(&path, e))
        };
        let tables = Tables {
            eye_in_hand_truth: table("eye_in_hand_truth.csv", TRUTH_HEADER)?,
            eye_to_hand_truth: table("eye_to_hand_truth.csv", TRUTH_HEADER)?,
            eye_in_hand_measured: table("eye_in_hand_measured.csv", MEASURED_HEADER)?,
            eye_to_hand_measured: table("eye_to_hand_measured.csv", MEASURED_HEADER)?,
        };
        Ok(Streams { dir: dir.to_owned(), scene: scene.clone(), landmark_used, tables, truth: None })
    }

    /// Frame `k`: both images, the true poses and the measured ones.
    fn write(&mut self, perception: &Perception, measurement: &Measurement) -> Result<(), LoopError> {
        let Some((k, time, c_m_o, c2_m_o2)) = self.truth else { return Ok(()) };
        let Some((eye_in_hand, eye_to_hand)) = perception.last_images() else { return Ok(()) };
        for (sub, image) in [("eye_in_hand", eye_in_hand), ("eye_to_hand", eye_to_hand)] {
            let path = self.dir.join(sub).join(format!("{k:05}.pgm"));
            image.write(&path).map_err(|e| io(&path, e))?;
        }
        let landmark = match (&measurement.landmark, self.landmark_used) {
            (Ok(l), _) => Ok(l.c2_m_o2),
            (Err(_), false) => Err(None),
            (Err(lost), true) => Err(Some(lost)),
        };
        let c_m_o_measured = measurement.c_m_o.as_ref().map(|p| *p).map_err(Some);
        let dir = self.dir.clone();
        let t = &mut self.tables;
        let rows: [(&mut RowFile, String, &str); 4] = [
            (&mut t.eye_in_hand_truth, truth_row(k, time, &c_m_o), "eye_in_hand_truth.csv"),
            (&mut t.eye_to_hand_truth, truth_row(k, time, &c2_m_o2), "eye_to_hand_truth.csv"),
            (&mut t.eye_in_hand_measured, measured_row(k, &c_m_o_measured), "eye_in_hand_measured.csv"),
            (&mut t.eye_to_hand_measured, measured_row(k, &landmark), "eye_to_hand_measured.csv"),
        ];
        for (file, row, name) in rows {
            file.append_line(&row).map_err(|e| io(&dir.join(name), e))?;
        }
        Ok(())
    }
}

/// Full precision (the shortest text that reads back as the same number).
fn pose_fields(pose: &Pose) -> String {
    pose_to_vector(pose).map(|v| v.to_string()).join(",")
}

fn truth_row(k: usize, time: f64, pose: &Pose) -> String {
    format!("{k},{time},{}", pose_fields(pose))
}

/// A measured pose, or why there is none (`None`: the case does not localize this sensor).
fn measured_row(k: usize, measured: &Result<Pose, Option<&Lost>>) -> String {
    match measured {
        Ok(pose) => format!("{k},{},ok,", pose_fields(pose)),
        Err(Some(lost)) => format!("{k},,,,,,,lost,{}", csv_text(&lost.reason)),
        Err(None) => format!("{k},,,,,,,not_localized,the case does not use this camera"),
    }
}

/// A `vpXmlParserCamera` file, the numbers at full precision so that it reads back exactly.
fn camera_xml(name: &str, camera: &CameraModel) -> String {
    let Intrinsics { px, py, u0, v0 } = camera.intrinsics;
    format!(
        "<?xml version=\"1.0\"?>\n<!-- The {name} camera of a cservo experiment run (vpXmlParserCamera format). -->\n<root>\n  <camera>\n    <name>{name}</name>\n    <image_width>{}</image_width>\n    <image_height>{}</image_height>\n    <model>\n      <type>perspectiveProjWithoutDistortion</type>\n      <px>{px:?}</px>\n      <py>{py:?}</py>\n      <u0>{u0:?}</u0>\n      <v0>{v0:?}</v0>\n    </model>\n  </camera>\n</root>\n",
        camera.width, camera.height
    )
}

impl Observer for Streams {
    fn truth(&mut self, truth: &Truth) -> Result<(), LoopError> {
        let c2_m_o2 = self.scene.c2_m_o2(&truth.plant.f_m_c);
        if truth.iteration == 0 {
            // The pose the loop's tracker starts from: the true cMo of the first frame.
            let path = self.dir.join("eye_in_hand.pos");
            let text = format!("{}\n", pose_to_vector(&truth.c_m_o).map(|v| v.to_string()).join(" "));
            write_whole(&path, &text).map_err(whole_error)?;
        }
        self.truth = Some((truth.iteration, truth.time, truth.c_m_o, c2_m_o2));
        Ok(())
    }

    fn step(&mut self, step: &Step) -> Result<(), LoopError> {
        self.write(step.perception, step.measurement)
    }

    fn end(&mut self, end: &Ending) -> Result<(), LoopError> {
        match end.measurement {
            Some(measurement) => self.write(end.perception, measurement),
            None => Ok(()),
        }
    }
}
