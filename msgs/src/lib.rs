//! serde mirrors of the evoswarm_msgs ROS 2 interface package.
