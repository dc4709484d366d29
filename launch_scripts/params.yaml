# ROS 2 parameters of an evoswarm swarm, for every node (`/**`): the same keys as a run
# configuration (docs/MODEL.md, `evoswarm run --config`), nested as in the TOML file.
# Robot ids come from the namespaces (/robot_<i>) or from `robot` per node.
#
#   robot_node --ros-args -r __ns:=/robot_3 --params-file launch_scripts/params.yaml
#   arena_node --out runs/ros --ros-args --params-file launch_scripts/params.yaml
/**:
  ros__parameters:
    robots: 30
    cycles: 300000
    seed: 1
    brain:
      mode: flexible          # flexible | fixed | mold
      t_mut: 100
      t_repr: 400             # reproduction period (not in the paper; docs/MODEL.md)
      selection: epochs       # epochs | encounters (own timers, hear who is in range)
      memory: false           # the memory genome of the paper's [12]
      recombination: 0.0      # probability of recombining the two best parents
      behaviour_mutation:
        scope: gene           # gene | byte: the two readings of mutation M (docs/MODEL.md)
      translator_mutation:
        epsilon: 0.001        # eps_trans = 1 permille
        scope: gene
    record:
      interval: 100
    distributed:
      clock: lockstep         # lockstep | realtime
      period_ms: 11.0         # realtime: the Jasmine IIIp's cycle
      timeout_s: 5.0          # lockstep: wait this long for a robot, then it keeps still
      viz_interval: 10        # cycles between /arena/poses, /tf and /arena/markers
      discovery: localhost    # localhost | subnet
      networks: []            # subnet: only interfaces in these networks, e.g. ["10.77.0.0/24"]
      link: dds               # dds | local (same host: perception/operation as Unix datagrams)
      offers: relayed         # relayed (the arena passes each robot its neighbours' offers) | shared
      direct_send: true       # dds: best-effort samples sent from the writing thread
      middleware: dds         # dds | zenoh (rmw_zenoh's conventions, through a router)
      zenoh_router: tcp/127.0.0.1:7447  # zenoh: the router this host's nodes connect to
      zenoh_routers: []       # zenoh: other hosts' routers this host's router joins
      checkpoint_interval: 10000  # cycles between checkpoints (launch --resume; 0: none)
      respawn: 3              # restarts of a robot process that died (from its state)
