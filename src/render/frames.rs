//! Both camera views of a run for people: annotated side by side (tracked model, constrained
//! points, active ones in orange as in Fig. 16/17, safe region in blue), as PNG frames every
//! few iterations and as one video of every iteration (Motion-JPEG, OpenCV's own encoder).
//! The video is closed (its RIFF sizes and index written) on every path: by [`FrameWriter::finish`],
//! or when the writer is dropped after an error or an interruption.

use crate::image::{write_mat, GrayImage};
use crate::render::annotate::{annotate, Highlights};
use opencv::core::{Mat, Size};
use opencv::prelude::*;
use opencv::videoio::VideoWriter;
use std::path::{Path, PathBuf};

pub struct FrameWriter {
    dir: PathBuf,
    png_every: usize,
    video: Option<VideoWriter>,
    video_path: PathBuf,
    pub written: usize,
}

fn cv(e: opencv::Error) -> String {
    e.message
}

impl FrameWriter {
    /// Frames go to `dir/frames/` (one PNG every `png_every` iterations) and `dir/views.avi`.
    pub fn new(dir: &Path, png_every: usize, video: bool) -> Result<Self, String> {
        let frames = dir.join("frames");
        std::fs::create_dir_all(&frames).map_err(|e| format!("{}: {e}", frames.display()))?;
        Ok(FrameWriter {
            dir: frames,
            png_every: png_every.max(1),
            video: video.then(VideoWriter::default).transpose().map_err(cv)?,
            video_path: dir.join("views.avi"),
            written: 0,
        })
    }

    /// One iteration's views, each with its highlights.
    pub fn write(
        &mut self,
        iteration: usize,
        eye_in_hand: (&GrayImage, &Highlights),
        eye_to_hand: (&GrayImage, &Highlights),
        last: bool,
    ) -> Result<(), String> {
        let left = annotate(eye_in_hand.0, eye_in_hand.1)?;
        let right = annotate(eye_to_hand.0, eye_to_hand.1)?;
        let mut both = Mat::default();
        opencv::core::hconcat2(left.mat(), right.mat(), &mut both).map_err(cv)?;
        if iteration.is_multiple_of(self.png_every) || last {
            let path = self.dir.join(format!("iter_{iteration:04}.png"));
            write_mat(&both, &path).map_err(|e| e.to_string())?;
            self.written += 1;
        }
        if let Some(video) = self.video.as_mut() {
            if !video.is_opened().map_err(cv)? {
                let fourcc = VideoWriter::fourcc('M', 'J', 'P', 'G').map_err(cv)?;
                let size = Size::new(both.cols(), both.rows());
                let path = self.video_path.to_string_lossy().into_owned();
                // OpenCV's own Motion-JPEG writer: FFmpeg's would first convert every frame's colour
                // space, which took more than the whole servo loop.
                let own = opencv::videoio::CAP_OPENCV_MJPEG;
                if !video.open_with_backend(&path, own, fourcc, 30.0, size, true).map_err(cv)? {
                    return Err(format!("{}: OpenCV cannot open a Motion-JPEG video", self.video_path.display()));
                }
            }
            video.write(&both).map_err(cv)?;
        }
        Ok(())
    }

    /// Closes the video, reporting OpenCV's error if it cannot.
    pub fn finish(mut self) -> Result<(), String> {
        match self.video.take() {
            Some(mut video) => video.release().map_err(cv),
            None => Ok(()),
        }
    }
}

impl Drop for FrameWriter {
    /// A run that stopped on an error still leaves a playable video of what it did.
    fn drop(&mut self) {
        if let Some(video) = self.video.as_mut() {
            let _ = video.release();
        }
    }
}
