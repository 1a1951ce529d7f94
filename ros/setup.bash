# TetherSim: the ROS 2 shell set-up of this prefix (the project's venv), as a colcon install
# space has one. Installed to <prefix>/setup.bash (from ros/setup.bash) by scripts/setup.sh.
#
#   source .venv/setup.bash       (in a shell where your ROS 2 installation is sourced)
#
# Then `ros2 run tether_sim ...`, `ros2 launch tether_sim ...` and `ros2 pkg ...` find the
# project's packages, and `ros2 topic echo /tether/state` (`ros2 interface show ...`) the
# tether_msgs interfaces. Each entry is added once:
#   AMENT_PREFIX_PATH  this prefix, first: all that ros2 run / ros2 launch need (the
#                      lib/<pkg>/ executables set up the rest themselves)
#   PYTHONPATH         lib/tethersim_ros_python, last: it holds only the tether_msgs Python
#                      package (a link into the venv's site-packages), so the ros2 CLI's
#                      Python imports the messages and nothing else of the project's venv
#   LD_LIBRARY_PATH    this prefix's lib, last: the tether_msgs rosidl libraries; the ROS 2
#                      installation's own libraries keep precedence
# tether_msgs' Python extensions are built for the project's Python (3.11): a ros2 CLI under
# another Python version cannot load them (ros2 run / ros2 launch still work; see README.md).

_tethersim_prefix=$(builtin cd "$(dirname "${BASH_SOURCE[0]}")" && pwd -P)

# _tethersim_add NAME ENTRY first|last: ENTRY into the :-list $NAME unless it holds it
_tethersim_add() {
    local name=$1 entry=$2 where=$3 value
    value=${!name:-}
    case ":$value:" in
        *":$entry:"*) return 0 ;;
    esac
    if [[ -z "$value" ]]; then
        value=$entry
    elif [[ "$where" == first ]]; then
        value=$entry:$value
    else
        value=$value:$entry
    fi
    export "$name=$value"
}

_tethersim_add AMENT_PREFIX_PATH "$_tethersim_prefix" first
if [[ -d "$_tethersim_prefix/lib/tethersim_ros_python" ]]; then
    _tethersim_add PYTHONPATH "$_tethersim_prefix/lib/tethersim_ros_python" last
fi
_tethersim_add LD_LIBRARY_PATH "$_tethersim_prefix/lib" last
unset -f _tethersim_add
unset _tethersim_prefix
