"""ros2 launch file of an evoswarm swarm: one arena_node and N robot_node processes.

    ros2 launch launch_scripts/swarm.launch.py robots:=30 \
        bin_dir:=$PWD/target/release params_file:=$PWD/launch_scripts/params.yaml out:=runs/ros

Every node is a launch_ros `Node`: the arena in the namespace /arena (its tool topics are
/arena/poses and /arena/markers), robot i in /robot_<i> (its id comes from the namespace), each
named by its executable. The binaries are plain executables, not installed into a ROS package, so
`executable` is their path and `package` is left out. Every node reads the same parameters file;
`robots` given here overrides it. The launch ends when the arena ends the run. ros2 launch keeps
each process's log under ~/.ros/log. Discovery stays on 127.0.0.1 (distributed.discovery:
localhost); with more than 12 processes the loopback needs multicast (see docs/PROTOCOL.md).

A robot that dies is started again (respawn) and continues from its state in OUT/state/, as
under `evoswarm launch` (docs/PROTOCOL.md, "Robot state").

Tested without ROS 2 by tests/interop/launch_file.py, which builds each Node's command line as
launch_ros does and runs the swarm from those command lines.
"""

from launch import LaunchDescription
from launch.actions import (
    DeclareLaunchArgument,
    EmitEvent,
    OpaqueFunction,
    RegisterEventHandler,
)
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def swarm(context):
    n = int(LaunchConfiguration("robots").perform(context))
    bin_dir = LaunchConfiguration("bin_dir").perform(context)
    params = LaunchConfiguration("params_file").perform(context)
    out = LaunchConfiguration("out").perform(context)
    parameters = [params, {"robots": n}]
    arena = Node(
        executable=f"{bin_dir}/arena_node",
        name="arena_node",
        namespace="/arena",
        arguments=["--out", out],
        parameters=parameters,
        output="screen",
    )
    robots = [
        Node(
            executable=f"{bin_dir}/robot_node",
            name="robot_node",
            namespace=f"/robot_{i}",
            arguments=["--state-dir", f"{out}/state"],
            parameters=parameters,
            output="log",
            respawn=True,
            respawn_delay=0.2,
        )
        for i in range(n)
    ]
    end = RegisterEventHandler(
        OnProcessExit(target_action=arena, on_exit=[EmitEvent(event=Shutdown(reason="run over"))])
    )
    return [arena, end] + robots


def generate_launch_description():
    return LaunchDescription(
        [
            DeclareLaunchArgument("robots", default_value="30"),
            DeclareLaunchArgument("bin_dir", default_value="target/release"),
            DeclareLaunchArgument("params_file", default_value="launch_scripts/params.yaml"),
            DeclareLaunchArgument("out", default_value="runs/ros"),
            OpaqueFunction(function=swarm),
        ]
    )
