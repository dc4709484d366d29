//! `arena_node`: the simulated field of a distributed swarm (see `evoswarm::ros::arena`).

fn main() -> std::process::ExitCode {
    evoswarm::ros::cli::arena_main()
}
