//! The demonstrations' state-policy rows as CSV, beside the ground truth
//! (docs/method.md §21): `demo_dump DEMOS_DIR > rows.csv`.
//!
//! One line per recorded frame: demonstration, t, the ground-truth pose, the
//! state features (goal distance and bearing from the odometry pose and the
//! run's own goal; the three capped sector minima), the command, and the
//! clearance of the robot's surface to the run's own map.

fn main() {
    let dir =
        std::path::PathBuf::from(std::env::args().nth(1).expect("usage: demo_dump DEMOS_DIR"));
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .expect("demos dir")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
        .collect();
    files.sort();
    let radius = sim2d::world::WorldConfig::default().robot.radius;
    println!("demo,t,x,y,theta,d_g,beta_g,s0,s1,s2,v,omega,clear,goal_x,goal_y");
    for (g, f) in files.iter().enumerate() {
        let run = sim2d::read::read_run(f).expect("read");
        let mut feat = [0.0; 5];
        for i in 0..run.len() {
            control::policy::state::features_into(
                &run.odom[i].pose,
                run.goal,
                &run.scans[i],
                1.5,
                &mut feat,
            );
            let p = run.pose[i];
            let c = run.map.distance_to_obstacles([p.x, p.y]) - radius;
            println!(
                "{g},{:.2},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4}",
                run.t[i],
                p.x,
                p.y,
                p.theta,
                feat[0],
                feat[1],
                feat[2],
                feat[3],
                feat[4],
                run.cmd[i].v,
                run.cmd[i].omega,
                c,
                run.goal[0],
                run.goal[1]
            );
        }
    }
}
