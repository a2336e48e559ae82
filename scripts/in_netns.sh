#!/usr/bin/env bash
# Run a command in a private network namespace with only loopback up (no packet leaves
# this host), with ROS 2 discovery restricted to localhost and the loopback-only Fast DDS
# profile. Falls back to running it directly (still localhost-only DDS) where unshare -n
# is not permitted, and says so.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export FASTRTPS_DEFAULT_PROFILES_FILE="$here/config/fastdds_localhost.xml"
export FASTDDS_DEFAULT_PROFILES_FILE="$here/config/fastdds_localhost.xml"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( RANDOM % 100 + 1 ))}"
if unshare -n true 2>/dev/null; then
  export MRM_IN_NETNS=1
  exec unshare -n bash -c 'ip link set lo up && ip route add 224.0.0.0/4 dev lo 2>/dev/null; exec "$@"' bash "$@"
fi
echo "[mrm] unshare -n not permitted here: running with localhost-only DDS instead" >&2
exec "$@"
