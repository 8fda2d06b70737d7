# Source this file (bash) to use the built workspace: the venv, the colcon install space, and the
# ROS settings the project runs with. Everything stays inside the checkout.
_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$_root/.venv/bin/activate"
# The wheels' setup leaves the ament prefix in the venv; colcon's setup adds our packages.
export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
# shellcheck disable=SC1091
source "$_root/install/setup.bash"
export RMW_IMPLEMENTATION=rmw_fastrtps_cpp
# Discovery and data stay on this machine: Fast DDS over loopback UDP only, no shared memory
# (the profile, pneumatic_joint_bringup/config/fastdds_loopback.xml, says why). The range is
# SUBNET so that rmw_fastrtps leaves the transports to that profile (LOCALHOST would replace
# them); the profile binds every socket to 127.0.0.1. ROS_DOMAIN_ID is chosen per run by the
# scripts and tests.
export FASTRTPS_DEFAULT_PROFILES_FILE="$_root/pneumatic_joint_bringup/config/fastdds_loopback.xml"
export ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET
# Node logs, the key file of a stack started by hand ($ROS_HOME/pneumatic_joint/stack.key) and
# matplotlib's cache go into the checkout, not the home directory.
export ROS_LOG_DIR="$_root/log/ros"
export ROS_HOME="$_root/log/ros_home"
export MPLCONFIGDIR="$_root/.venv/mplconfig"
export PYTHONDONTWRITEBYTECODE=1
unset _root
