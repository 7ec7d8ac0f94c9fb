//! The two fault fixes in closed loop (docs/method.md §20): under
//! `fault_corrupt_beams` a corrupt beam is not read as an obstacle (the
//! demonstrator, which stood still at its start, reaches the goal) while a
//! real obstacle still stops the robot (a controller driving into the box is
//! stopped by the safety layer; the sanitised scan keeps the box's returns).
//! The weak-wheel fix is tested in `safety::filter` and `safety::response`.

use control::controller::ConstantCommand;
use control::demonstrator::{Demonstrator, DemonstratorConfig};
use control::episode::{EpisodeLimits, Outcome, run_episode};
use control::eval::Case;
use control::safety::{SafetyConfig, SafetyLayer};
use control::sanitise::{ScanCheckConfig, sanitise_scan};
use sim2d::world::{World, WorldConfig};
use sim2d::{LaserScan, Map, Pose2, Twist};

/// The suite's noisy world with `case`'s fault on top.
fn world_config(case: Case) -> WorldConfig {
    let mut c = WorldConfig::default();
    c.sensor.noise = true;
    c.odom_slip = 0.05;
    case.world_config(&c)
}

fn limits(t: f64) -> EpisodeLimits {
    EpisodeLimits {
        max_time_s: t,
        ..EpisodeLimits::default()
    }
}

#[test]
fn a_corrupt_beam_is_no_obstacle_for_the_demonstrator() {
    let map = Map::builtin("task1").unwrap();
    let config = world_config(Case::FaultCorruptBeams);
    let mut world = World::new(&map, config).unwrap();
    let mut demo = Demonstrator::new(DemonstratorConfig::for_world(&config)).unwrap();
    let start = Pose2 {
        x: 1.5,
        y: 3.0,
        theta: 0.0,
    };
    let ep = run_episode(&mut world, &mut demo, start, 11, limits(40.0), None).unwrap();
    // Before the sanitiser it read the negative garbage as "too close" and
    // never moved from the start.
    assert_eq!(
        ep.outcome,
        Outcome::Reached,
        "{:?} after {} s",
        ep.outcome,
        ep.time_s
    );
}

#[test]
fn the_box_stays_in_a_corrupted_scan_and_still_stops_the_robot() {
    let map = Map::builtin("task1").unwrap();
    let start = Pose2 {
        x: 2.3,
        y: 3.0,
        theta: 0.0,
    };
    // The same scans with and without the corruption (its own random
    // stream): the beams the fault left alone that saw the box are kept
    // (all but a handful), and so is the box's nearest return.
    let faulty = world_config(Case::FaultCorruptBeams);
    let clean = world_config(Case::InRegion);
    let (mut wf, mut wc) = (
        World::new(&map, faulty).unwrap(),
        World::new(&map, clean).unwrap(),
    );
    let (mut of, mut oc) = (wf.reset(start, 5).unwrap(), wc.reset(start, 5).unwrap());
    let mut out = LaserScan::default();
    let cfg = ScanCheckConfig::default();
    let (mut kept, mut real, mut phantoms, mut phantoms_kept) = (0, 0, 0, 0);
    for _ in 0..20 {
        let s = sanitise_scan(&cfg, &of.scan, &mut out);
        assert!(s.suspect());
        // The nearest real return (the box), and the nearest one kept.
        let (mut near_real, mut near_kept) = (f64::INFINITY, f64::INFINITY);
        for ((&f, &c), &o) in of.scan.ranges.iter().zip(&oc.scan.ranges).zip(&out.ranges) {
            let valid = |r: f64| r.is_finite() && (0.45..=4.0).contains(&r);
            if f.to_bits() == c.to_bits() && valid(c) {
                real += 1;
                kept += usize::from(o.to_bits() == c.to_bits());
                near_real = near_real.min(c);
                if o.to_bits() == c.to_bits() {
                    near_kept = near_kept.min(c);
                }
            } else if f.to_bits() != c.to_bits() && valid(f) {
                phantoms += 1;
                phantoms_kept += usize::from(o.is_finite());
            }
        }
        assert!(
            near_real.is_finite() && near_kept - near_real < 0.01,
            "nearest real return {near_real} m, nearest kept {near_kept} m"
        );
        let cmd = Twist { v: 0.2, omega: 0.0 };
        of = wf.step(cmd).unwrap();
        oc = wc.step(cmd).unwrap();
    }
    // A return loses its support only when every neighbour within two
    // beams was corrupted (or at an edge whose neighbour was): a handful.
    assert!(
        real > 5000 && kept * 1000 >= real * 999,
        "kept {kept} of {real} real returns"
    );
    assert!(
        phantoms > 100 && phantoms_kept * 5 < phantoms,
        "kept {phantoms_kept} of {phantoms} phantom returns"
    );
    // Closed loop: a controller driving at the box is stopped short of it.
    let mut world = World::new(&map, faulty).unwrap();
    let mut layer = SafetyLayer::new(
        Box::new(ConstantCommand(Twist { v: 0.6, omega: 0.0 })),
        SafetyConfig::default(),
    )
    .unwrap();
    let ep = run_episode(&mut world, &mut layer, start, 1, limits(5.0), None).unwrap();
    assert_eq!(ep.collisions, 0, "min clearance {}", ep.min_clearance_m);
    let gap = 3.5 - ep.poses.last().unwrap().x - 0.177;
    assert!(gap > 0.0 && gap < 0.15, "stopped {gap} m short of the box");
}
