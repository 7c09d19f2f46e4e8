#!/usr/bin/env bash
# The systemd units under deploy/systemd: `systemd-analyze verify` accepts each with no warning
# (an unknown or misplaced key is only a warning there), run against the binaries just built,
# and each keeps the hardening docs/deployment.md promises.
#   systemd_units_test.sh SOURCE_DIR BUILD_DIR
set -euo pipefail
src=$1 build=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
declare -A binary=([vgm-roverd]=rover_daemon/vgm-roverd [vgm-groundd]=server/vgm-groundd
                   [vgm-testbed]=hw/vgm-testbed)
fail=0
for unit in "$src"/deploy/systemd/*.service; do
  name=$(basename "$unit" .service)
  [[ -n "${binary[$name]:-}" ]] || { echo "FAIL $name: no binary known for it"; fail=1; continue; }
  sed "s|/usr/local/bin/$name|$build/${binary[$name]}|" "$unit" >"$work/$name.service"
  if ! out=$(systemd-analyze verify --man=no "$work/$name.service" 2>&1) || [[ -n "$out" ]]; then
    echo "FAIL $name: systemd-analyze verify: $out"
    fail=1
  fi
  for key in User=vgm NoNewPrivileges=yes ProtectSystem=strict ProtectHome=yes PrivateTmp=yes \
             Restart=on-failure RestartPreventExitStatus=2 CapabilityBoundingSet= \
             SystemCallFilter=@system-service; do
    grep -qx "$key" "$unit" || { echo "FAIL $name: no $key"; fail=1; }
  done
  # The daemons with a database may write only their own state folder.
  if [[ $name != vgm-testbed ]]; then
    dir=${name#vgm-}; dir=${dir%d}
    grep -qx "ReadWritePaths=/var/lib/vgm/$dir" "$unit" || { echo "FAIL $name: ReadWritePaths"; fail=1; }
  fi
  [[ $fail == 0 ]] && echo "ok   $name"
done
exit $fail
