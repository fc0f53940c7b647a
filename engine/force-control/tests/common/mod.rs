//! A spring environment for the controller's tests: a flat wall (a table) of stiffness `k` at
//! `z = wall_z` in the base frame, a position-controlled arm that reaches the commanded TCP pose
//! through a first-order servo lag, and an ATI Gamma-like sensor (bias, end-effector gravity,
//! Gaussian noise, quantisation to the sensor's resolution).
#![allow(dead_code)]

use driver_api::{Pose, Timestamp, Wrench};
use force_control::{
    ControlOutput, ControllerConfig, ForceController, ForceTask, Payload, StopConditions,
    WrenchCompensator,
};
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;
use std::time::Duration;

/// Resolution of the ATI Gamma SI-32-2.5: Fx, Fy 1/160 N; Fz 1/80 N; Tx, Ty 1/2000 N·m; Tz 1/4000 N·m.
pub const RESOLUTION: [f64; 6] = [
    1.0 / 160.0,
    1.0 / 160.0,
    1.0 / 80.0,
    1.0 / 2000.0,
    1.0 / 2000.0,
    1.0 / 4000.0,
];

pub const GRIPPER: Payload = Payload {
    mass: 0.9,
    com_in_sensor: Vector3::new(0.002, -0.003, 0.07),
    ..Payload::NONE
};

/// TCP 150 mm below the sensor along the sensor's z (the sensor's z points down, at the table).
pub fn tcp_in_sensor() -> Pose {
    Pose::from_parts(
        Translation3::new(0.0, 0.0, 0.15),
        UnitQuaternion::identity(),
    )
}

#[derive(Debug, Clone)]
pub struct SpringWall {
    pub stiffness: f64,
    pub wall_z: f64,
    pub servo_lag: f64,
    pub noise_std: f64,
    pub bias: Wrench,
    pub dt: f64,
    /// Actual TCP pose.
    pub tcp: Pose,
    rng: ChaCha8Rng,
}

impl SpringWall {
    /// Tool pointing down at (0.4, 0.1, wall_z + height).
    pub fn new(stiffness: f64, height: f64, servo_lag: f64, seed: u64) -> Self {
        let tcp = Pose::from_parts(
            Translation3::new(0.4, 0.1, height),
            UnitQuaternion::from_euler_angles(PI, 0.0, 0.0),
        );
        Self {
            stiffness,
            wall_z: 0.0,
            servo_lag,
            noise_std: 0.02,
            bias: Wrench::new(
                Vector3::new(0.8, -0.4, 2.5),
                Vector3::new(0.02, 0.01, -0.005),
            ),
            dt: 1e-3,
            tcp,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    pub fn sensor_pose(&self) -> Pose {
        self.tcp * tcp_in_sensor().inverse()
    }

    /// True force the wall exerts on the tool along base +z (N), >= 0.
    pub fn wall_force(&self) -> f64 {
        let penetration = self.wall_z - self.tcp.translation.vector.z;
        (self.stiffness * penetration).max(0.0)
    }

    fn gauss(&mut self) -> f64 {
        // Box-Muller.
        let u1: f64 = self.rng.random_range(f64::EPSILON..1.0);
        let u2: f64 = self.rng.random_range(0.0..1.0);
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    }

    /// The raw sensor reading now.
    pub fn read(&mut self) -> Wrench {
        let sensor = self.sensor_pose();
        let f_base = Vector3::new(0.0, 0.0, self.wall_force());
        let f_sensor = sensor.rotation.inverse_transform_vector(&f_base);
        let r = tcp_in_sensor().translation.vector;
        let external = Wrench::new(f_sensor, r.cross(&f_sensor));
        let gravity = WrenchCompensator::new(GRIPPER).gravity_wrench(&sensor);
        let mut v = (self.bias + gravity + external).to_vector6();
        for (i, res) in RESOLUTION.iter().enumerate() {
            let scale = if i < 3 {
                self.noise_std
            } else {
                self.noise_std * 0.01
            };
            v[i] += scale * self.gauss();
            v[i] = (v[i] / res).round() * res;
        }
        Wrench::from_vector6(&v)
    }

    /// Advances the arm one period towards `commanded` (first-order lag, exact discretisation).
    pub fn advance(&mut self, commanded: &Pose) {
        let a = 1.0 - (-self.dt / self.servo_lag).exp();
        let p = self.tcp.translation.vector;
        let target = commanded.translation.vector;
        self.tcp.translation.vector = p + (target - p) * a;
        self.tcp.rotation = self.tcp.rotation.slerp(&commanded.rotation, a);
    }
}

/// Figures of one run.
#[derive(Debug, Clone, Copy, Default)]
pub struct RunFigures {
    pub stiffness: f64,
    pub servo_lag: f64,
    /// First instant the wall pushes back (s).
    pub touch: f64,
    /// First instant the controller declares contact (s).
    pub contact_detected: f64,
    /// Peak true contact force (N).
    pub peak: f64,
    /// Settling instant: after it the true force stays within ±0.5 N of the setpoint (s).
    pub settled: f64,
    /// Mean true force error over the last 200 ms (N).
    pub steady_error: f64,
    /// Standard deviation of the true force over the last 200 ms (N).
    pub steady_std: f64,
    /// Largest filtered force the controller saw (N) and largest |raw Fz| (N).
    pub peak_raw: f64,
    pub faulted: bool,
    pub max_speed: f64,
}

pub const SETPOINT: f64 = 5.0;
pub const BAND: f64 = 0.5;

/// From `height` above the wall, push down to 5 N for `duration` s under the default task.
pub fn run_contact(
    stiffness: f64,
    servo_lag: f64,
    height: f64,
    duration: f64,
    seed: u64,
) -> RunFigures {
    run_contact_with(stiffness, servo_lag, height, duration, seed, |t| t)
}

pub fn run_contact_with(
    stiffness: f64,
    servo_lag: f64,
    height: f64,
    duration: f64,
    seed: u64,
    tweak: impl Fn(ForceTask) -> ForceTask,
) -> RunFigures {
    let mut env = SpringWall::new(stiffness, height, servo_lag, seed);
    let config = ControllerConfig {
        compensator: WrenchCompensator::new(GRIPPER),
        tcp_in_sensor: tcp_in_sensor(),
        ..ControllerConfig::default()
    };
    let mut ctl = ForceController::new(config).unwrap();
    // Tare in free space on the mean of 200 readings (bias only; gravity comes from the payload model).
    let mut mean = Wrench::ZERO;
    for _ in 0..200 {
        let w = env.read();
        mean = mean + Wrench::new(w.force / 200.0, w.torque / 200.0);
    }
    ctl.tare(&mean, &env.sensor_pose()).unwrap();
    // Task frame = base frame: push along −z with 5 N.
    let task = tweak(
        ForceTask::force_along_z(Pose::identity(), -SETPOINT).with_stop(StopConditions::default()),
    );
    ctl.configure(task).unwrap();
    let reference = env.tcp;
    let steps = (duration / env.dt).round() as usize;
    let mut fig = RunFigures {
        stiffness,
        servo_lag,
        touch: f64::NAN,
        contact_detected: f64::NAN,
        ..Default::default()
    };
    let tail_from = steps.saturating_sub(200);
    let (mut sum, mut sum2) = (0.0, 0.0);
    let mut last_outside = 0.0;
    let mut prev_cmd = reference;
    for k in 0..steps {
        let t = k as f64 * env.dt;
        let now: Timestamp = Duration::from_micros(k as u64 * 1000);
        let raw = env.read();
        fig.peak_raw = fig.peak_raw.max(raw.force.z.abs());
        let out: ControlOutput = ctl.update(now, &raw, &env.sensor_pose(), &reference);
        if out.stop.is_some_and(|s| s.is_fault()) {
            fig.faulted = true;
        }
        let v =
            (out.commanded_pose.translation.vector - prev_cmd.translation.vector).norm() / env.dt;
        fig.max_speed = fig.max_speed.max(v);
        prev_cmd = out.commanded_pose;
        if out.state.in_contact && fig.contact_detected.is_nan() {
            fig.contact_detected = t;
        }
        env.advance(&out.commanded_pose);
        let f = env.wall_force();
        if f > 0.0 && fig.touch.is_nan() {
            fig.touch = t;
        }
        fig.peak = fig.peak.max(f);
        if (f - SETPOINT).abs() > BAND {
            last_outside = t + env.dt;
        }
        if k >= tail_from {
            sum += f - SETPOINT;
            sum2 += (f - SETPOINT) * (f - SETPOINT);
        }
    }
    let n = (steps - tail_from) as f64;
    fig.steady_error = sum / n;
    fig.steady_std = (sum2 / n - fig.steady_error * fig.steady_error)
        .max(0.0)
        .sqrt();
    fig.settled = last_outside;
    fig
}
