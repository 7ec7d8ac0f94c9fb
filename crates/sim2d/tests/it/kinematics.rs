//! Differential-drive kinematics: arcs, limits, odometry.

use sim2d::odometry::integrate_arc;
use sim2d::world::WorldConfig;
use sim2d::{Pose2, Twist};

use crate::{open_map, pose, world_at};

/// The ideal unicycle under the same rate limits: the reference a constant
/// command must follow. The world's limiter holds each physics step's twist
/// for the whole step (v = min(a·(k+1)·h, v_cmd) in step k), so the
/// reference does too, and integrates each step exactly as an arc. A
/// continuous ramp a·t instead is half a step out, which leaves a correct
/// world 4 mrad and 2.5 mm off, and one without the mid-step heading
/// (see [`ARC_TOLERANCE`]) 2.53 mm: it could not tell the two apart.
fn reference(cfg: &WorldConfig, cmd: Twist, t_end: f64) -> Pose2 {
    let h = 1.0 / cfg.physics_hz;
    let n = (t_end / h).round() as usize;
    let mut p = Pose2::default();
    for k in 1..=n {
        let t = k as f64 * h;
        let tw = Twist {
            v: (cfg.robot.max_accel * t).min(cmd.v),
            omega: (cfg.robot.max_alpha * t).min(cmd.omega),
        };
        p = integrate_arc(p, tw, h);
    }
    p
}

/// How far (m, rad) the world may be from [`reference`] over the test's
/// 10 s arc. It measures 6 µm in position, 10 µrad in heading and 2 µm in
/// the circle's centre: Rapier turns the body by a linearised rotation, the
/// reference exactly. Without the mid-step heading in `World::physics_step`
/// (the body moving along the heading it starts the step with), each step's
/// chord turns by ω·h/2 = 4 mrad, and position and centre are 5.0 mm off.
/// 0.1 mm sits 17 times above the first and 50 times below the second.
const ARC_TOLERANCE: f64 = 1e-4;

#[test]
fn constant_twist_traces_the_analytic_arc_within_limits() {
    let map = open_map(20.0, 20.0, vec![]);
    let cfg = WorldConfig::default();
    let cmd = Twist { v: 0.5, omega: 0.8 };
    let start = pose(10.0, 10.0, 0.0);
    let mut world = world_at(&map, cfg, start);
    let dt = 1.0 / cfg.control_hz;
    let mut prev = world.observation().odom.twist;
    for k in 1..=200 {
        let obs = world.step(cmd).unwrap();
        let t = k as f64 * dt;
        let r = reference(&cfg, cmd, t);
        let (gx, gy) = (obs.pose.x - start.x, obs.pose.y - start.y);
        let err = (gx - r.x).hypot(gy - r.y);
        assert!(
            err < ARC_TOLERANCE,
            "t = {t}: off the reference arc by {err} m"
        );
        let dth = base::angle::wrap_angle(obs.pose.theta - r.theta);
        assert!(dth.abs() < ARC_TOLERANCE, "t = {t}: heading off by {dth}");
        // Acceleration limits hold between control steps.
        let tw = obs.odom.twist;
        assert!((tw.v - prev.v).abs() <= cfg.robot.max_accel * dt + 1e-9);
        assert!((tw.omega - prev.omega).abs() <= cfg.robot.max_alpha * dt + 1e-9);
        prev = tw;
        // Once at speed, the path is a circle of radius v / ω.
        if t > 1.0 {
            let rad = cmd.v / cmd.omega;
            assert!((tw.v - cmd.v).abs() < 1e-9 && (tw.omega - cmd.omega).abs() < 1e-9);
            let (s, c) = obs.pose.theta.sin_cos();
            let centre = (obs.pose.x - rad * s, obs.pose.y + rad * c);
            let (s0, c0) = r.theta.sin_cos();
            let rc = (start.x + r.x - rad * s0, start.y + r.y + rad * c0);
            let off = (centre.0 - rc.0).hypot(centre.1 - rc.1);
            assert!(off < ARC_TOLERANCE, "t = {t}: circle centre off by {off} m");
        }
    }
}

#[test]
fn velocity_limits_saturate_commands() {
    let map = open_map(40.0, 40.0, vec![]);
    let cfg = WorldConfig::default();
    let mut world = world_at(&map, cfg, pose(5.0, 20.0, 0.0));
    for _ in 0..60 {
        world
            .step(Twist {
                v: 3.0,
                omega: -20.0,
            })
            .unwrap();
    }
    let tw = world.observation().odom.twist;
    assert!((tw.v - cfg.robot.max_v).abs() < 1e-9, "{tw:?}");
    assert!((tw.omega + cfg.robot.max_omega).abs() < 1e-9, "{tw:?}");
}

#[test]
fn odometry_follows_ground_truth_without_slip_and_drifts_with_it() {
    let map = open_map(20.0, 20.0, vec![]);
    let cmds: Vec<Twist> = (0..200)
        .map(|k| Twist {
            v: 0.4,
            omega: (k as f64 * 0.05).sin(),
        })
        .collect();
    let run = |slip: f64, seed: u64| {
        let cfg = WorldConfig {
            odom_slip: slip,
            ..WorldConfig::default()
        };
        let mut world = world_at(&map, cfg, pose(10.0, 10.0, 0.2));
        world.reset(pose(10.0, 10.0, 0.2), seed).unwrap();
        let mut last = world.observation().clone();
        for c in &cmds {
            last = world.step(*c).unwrap();
        }
        last
    };
    let clean = run(0.0, 1);
    let dp = (clean.odom.pose.x - clean.pose.x).hypot(clean.odom.pose.y - clean.pose.y);
    // Not bit-equal: Rapier's solver integrates rotation linearised
    // (renormalised cos/sin), the odometry exactly; over 10 s that is µm.
    assert!(dp < 1e-4, "odometry drifted {dp} m without slip");
    let dth = base::angle::wrap_angle(clean.odom.pose.theta - clean.pose.theta);
    assert!(dth.abs() < 1e-5, "heading drifted {dth}");
    let slip_a = run(0.05, 1);
    let slip_b = run(0.05, 1);
    let slip_c = run(0.05, 2);
    assert_eq!(slip_a.odom, slip_b.odom);
    assert_ne!(slip_a.odom, slip_c.odom);
    assert_eq!(
        slip_a.pose, clean.pose,
        "slip noise must not change the ground truth"
    );
    let drift = (slip_a.odom.pose.x - slip_a.pose.x).hypot(slip_a.odom.pose.y - slip_a.pose.y);
    assert!(drift > 1e-3, "slip produced no drift ({drift})");
}
