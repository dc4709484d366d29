//! `robot_node`: one robot of a distributed swarm (see `evoswarm::ros::robot`).

fn main() -> std::process::ExitCode {
    evoswarm::ros::cli::robot_main()
}
