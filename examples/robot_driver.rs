//! Where a real robot's driver goes: a [`Driver`] wraps any [`VelocityRobot`], reads a real
//! clock, sends one command per period and sleeps to the next tick. Here it drives the simulated
//! Panda by PBVS towards a camera pose 5 cm lower and turned by 20°; on a real arm the marked
//! lines call its own API instead (libfranka's `franka::Robot`, or ViSP's
//! `vpRobot::setVelocity` / `getPosition`).
//!
//! Run: `cargo run --example robot_driver -- --iterations 60` (60 periods of 1/30 s, 2 s).

use constrained_servo::control::{Controller, ControllerSettings};
use constrained_servo::geometry::{pose_from_vector, Pose};
use constrained_servo::robot::{Panda, PandaSettings, RobotError, VelocityFrame, VelocityRobot};
use constrained_servo::tasks::pbvs_group;
use nalgebra::DVector;
use std::error::Error;
use std::time::{Duration, Instant};

/// One command per period on a wall clock.
struct Driver<R: VelocityRobot> {
    robot: R,
    period: Duration,
    next_tick: Instant,
    /// Periods whose command was sent after their tick (the law took longer than a period).
    late: usize,
}

impl<R: VelocityRobot> Driver<R> {
    fn new(robot: R) -> Result<Self, Box<dyn Error>> {
        let period = Duration::try_from_secs_f64(robot.period())?;
        // A real driver connects here: `franka::Robot::new(ip)`, or `vpRobotFranka::connect`,
        // then switches to velocity control (`vpRobot::setRobotState(STATE_VELOCITY_CONTROL)`).
        Ok(Driver { robot, period, next_tick: Instant::now() + period, late: 0 })
    }

    /// The camera pose now. A real driver reads the robot's state here (`robot.readOnce()`'s
    /// `q` through the model, or `vpRobot::getPosition(vpRobot::END_EFFECTOR_FRAME, ...)`).
    fn camera_pose(&self) -> Result<Pose, RobotError> {
        self.robot.camera_pose()
    }

    /// Sends `velocity` for one period, then waits for the next tick. A real driver sends here
    /// (`vpRobot::setVelocity(vpRobot::JOINT_STATE, q̇)`, or hands q̇ to libfranka's 1 kHz
    /// `franka::JointVelocities` callback, which holds it until the next one); the simulated
    /// robot integrates it over the period at once.
    fn send(&mut self, frame: VelocityFrame, velocity: &DVector<f64>) -> Result<DVector<f64>, RobotError> {
        if Instant::now() > self.next_tick {
            self.late += 1;
        }
        let applied = self.robot.set_velocity(frame, velocity)?;
        let now = Instant::now();
        if let Some(wait) = self.next_tick.checked_duration_since(now) {
            std::thread::sleep(wait);
        }
        // A late period does not shorten the following ones: the clock restarts from now.
        self.next_tick = self.next_tick.max(now) + self.period;
        Ok(applied)
    }

    /// Stops the robot: zero velocity (a real driver then leaves velocity control,
    /// `vpRobot::setRobotState(STATE_STOP)`).
    fn stop(&mut self) -> Result<(), RobotError> {
        self.send(VelocityFrame::Joint, &DVector::zeros(self.robot.joint_count())).map(|_| ())
    }
}

/// `--iterations N` (default 120, 4 s), N from 1 to 100 000.
fn iterations() -> Result<usize, String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.as_slice() {
        [] => Ok(120),
        [flag, value] if flag == "--iterations" => match value.parse::<usize>() {
            Ok(n) if (1..=100_000).contains(&n) => Ok(n),
            _ => Err(format!("--iterations {value}: need a whole number from 1 to 100000")),
        },
        _ => Err(format!("usage: robot_driver [--iterations N]; got {args:?}")),
    }
}

fn main() -> Result<(), Box<dyn Error>> {
    let iterations = iterations()?;
    let mut driver = Driver::new(Panda::new(&Panda::READY, PandaSettings::default())?)?;
    // The goal: the camera 5 cm further along its optical axis and turned by 20° about it.
    let f_m_cd = driver.camera_pose()? * pose_from_vector(&[0.0, 0.0, 0.05, 0.0, 0.0, 20f64.to_radians()]);
    let mut controller = Controller::new(ControllerSettings::default());
    let start = Instant::now();
    for _ in 0..iterations {
        let cd_m_c = f_m_cd.inverse() * driver.camera_pose()?;
        let jacobian = driver.robot.camera_jacobian()?;
        let step = controller.step(&[pbvs_group(&cd_m_c, &jacobian)])?;
        driver.send(VelocityFrame::Joint, &step.q_dot)?;
    }
    driver.stop()?;
    let elapsed = start.elapsed().as_secs_f64();
    let error = f_m_cd.inverse() * driver.camera_pose()?;
    println!(
        "{iterations} periods in {elapsed:.3} s (mean {:.1} ms for {:.1} ms asked, {} late); camera {:.2} mm and {:.3}° from the goal",
        1e3 * elapsed / (iterations + 1) as f64,
        1e3 * driver.period.as_secs_f64(),
        driver.late,
        1e3 * error.translation.vector.norm(),
        error.rotation.angle().to_degrees()
    );
    Ok(())
}
