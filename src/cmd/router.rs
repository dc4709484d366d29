//! `evoswarm router`: the Zenoh router of a host's swarm (`distributed.middleware = "zenoh"`;
//! `crate::ros::rmw_zenoh::router`), as `zenohd` or ROS 2's `rmw_zenohd` would be. `evoswarm
//! launch` starts one; this command is for a host whose nodes are started otherwise.

/// Where the router listens and which other routers it joins.
#[derive(clap::Args)]
pub struct RouterArgs {
    /// The endpoint it listens on: the `distributed.zenoh_router` its nodes connect to.
    #[arg(long, default_value = "tcp/127.0.0.1:7447")]
    pub listen: Vec<String>,
    /// Another host's router to connect to (repeat for several): `distributed.zenoh_routers`.
    #[arg(long)]
    pub connect: Vec<String>,
}

impl RouterArgs {
    pub fn run(self) -> anyhow::Result<()> {
        crate::ros::node::init_logging(None);
        crate::ros::rmw_zenoh::block_on_router(&self.listen, &self.connect)
    }
}
