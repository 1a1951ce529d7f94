# TetherSim: sourced by the ROS 2 executables <prefix>/lib/<pkg>/<exe> (ros/bin/<pkg>/<exe>;
# this file is installed to <prefix>/share/tether_sim/exec_node.sh). It runs the node module
# $TETHERSIM_NODE_MODULE with the executable's arguments under the project's own interpreter,
# set up for this prefix whatever environment the caller has (`ros2 run` or `ros2 launch` of
# a ROS 2 installation with a Python of its own, a bare `env -i`):
#   * interpreter: <prefix>/bin/python3 by absolute path, not the python3 on PATH, with -P
#     (the working directory is not put on sys.path: the installed packages, not a checkout's);
#   * AMENT_PREFIX_PATH: <prefix> first (the project's rmw, type supports and tether_msgs before
#     another installation's), the caller's entries after it;
#   * LD_LIBRARY_PATH: <prefix>/lib (the rosidl libraries of tether_msgs, built here without an
#     RPATH) and the ros-* wheels' bundled site-packages/ros_*.libs first, the caller's after,
#     and _ROS_WHEELS_BOOTSTRAP_COMPLETE=1: what the wheels' start-up hook
#     (ros_wheels_bootstrapper) sets. That hook skips its set-up when it inherits the guard,
#     as it does from a ros2 CLI that is itself a ROS wheels Python, so it is done here;
#   * PYTHONPATH: entries holding an rclpy package (another ROS 2 installation's site-packages)
#     are dropped, so the node imports the project's rclpy; other entries (your own controller
#     or model packages) stay.
# POSIX sh; the caller sets TETHERSIM_NODE_MODULE and sources this file with its "$@".

_tethersim_self=$(readlink -f -- "$0") || exit 127
_tethersim_prefix=$(cd -- "${_tethersim_self%/*}/../.." && pwd -P) || exit 127
_tethersim_python="$_tethersim_prefix/bin/python3"
if [ ! -x "$_tethersim_python" ]; then
    echo "$0: no $_tethersim_python: TetherSim's lib/<pkg>/ executables run the Python of the" \
        "prefix they are installed in (install with scripts/setup.sh)" >&2
    exit 127
fi

# $1 (a :-list) with each entry of $2 (a :-list) that $1 does not hold appended
_tethersim_merge() {
    _tm_out=$1
    _tm_ifs=$IFS
    IFS=:
    for _tm_e in $2; do
        [ -n "$_tm_e" ] || continue
        case ":$_tm_out:" in
            *":$_tm_e:"*) ;;
            *) _tm_out=${_tm_out:+$_tm_out:}$_tm_e ;;
        esac
    done
    IFS=$_tm_ifs
    printf '%s' "$_tm_out"
}

AMENT_PREFIX_PATH=$(_tethersim_merge "$_tethersim_prefix" "${AMENT_PREFIX_PATH:-}")
export AMENT_PREFIX_PATH

_tethersim_libs="$_tethersim_prefix/lib"
for _tethersim_d in "$_tethersim_prefix"/lib/python3*/site-packages/ros_*.libs; do
    [ -d "$_tethersim_d" ] && _tethersim_libs="$_tethersim_libs:$_tethersim_d"
done
LD_LIBRARY_PATH=$(_tethersim_merge "$_tethersim_libs" "${LD_LIBRARY_PATH:-}")
export LD_LIBRARY_PATH
_ROS_WHEELS_BOOTSTRAP_COMPLETE=1
export _ROS_WHEELS_BOOTSTRAP_COMPLETE

if [ -n "${PYTHONPATH:-}" ]; then
    _tethersim_pp=
    _tethersim_ifs=$IFS
    IFS=:
    for _tethersim_d in $PYTHONPATH; do
        [ -n "$_tethersim_d" ] && [ ! -d "$_tethersim_d/rclpy" ] \
            && _tethersim_pp=${_tethersim_pp:+$_tethersim_pp:}$_tethersim_d
    done
    IFS=$_tethersim_ifs
    if [ -n "$_tethersim_pp" ]; then
        PYTHONPATH=$_tethersim_pp
        export PYTHONPATH
    else
        unset PYTHONPATH
    fi
fi

exec "$_tethersim_python" -P -m "$TETHERSIM_NODE_MODULE" "$@"
