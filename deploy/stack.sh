#!/usr/bin/env bash
# The whole operations stack on one machine, on its embedded defaults: the simulated testbed
# (data/testbed with a drawn truth), vgm-roverd (manual sol clock) and vgm-groundd (SQLite), then
# the sol-by-sol story through vgmctl: sol 1 calibration sweep, a designated rock, proposals
# from every algorithm, sol 2 the move with the lowest predicted residual, sol 3 the same
# algorithm's online refinement.
# Expects a build in BUILD_DIR (default build/); deploy/run.sh builds first.
# --keep: leave the stack running at the end (until Ctrl-C) and say how to open vgm-review on it.
set -euo pipefail
keep=0
[ "${1:-}" = "--keep" ] && keep=1
cd "$(dirname "$0")/.."
build=${BUILD_DIR:-build}
work=${STACK_DIR:-$build/stack}
vgm=$build/tools/vgm/vgm
rm -rf "$work"
mkdir -p "$work"
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; }
trap cleanup EXIT

# Waits for the last started process's ready line in its log; prints the line.
ready() {
  local pid=${pids[-1]}
  for _ in $(seq 1 600); do
    if grep -q " ready " "$1" 2>/dev/null; then grep -m1 " ready " "$1"; return 0; fi
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.1
  done
  echo "stack: $1 never became ready:" >&2; cat "$1" >&2; return 1
}
field() { sed -n "s/.*$1=\([^ ]*\).*/\1/p" <<<"$2"; }

# Every link is mutual TLS (docs/security.md): a CA made for this run, a server certificate per
# daemon, the ground's and the rover's client certificates, and "ops" for the people's clients
# (they name their user by token over it).
certs=$(cd "$work" && pwd)/certs  # absolute: configurations resolve paths from their folder
bash deploy/make-certs.sh "$certs" --clients "groundd roverd ops" >/dev/null
export VGM_TLS_CA=$certs/ca.pem VGM_TLS_CERT=$certs/ops.pem VGM_TLS_KEY=$certs/ops.key
tls() { printf '{"cert": "%s/%s.pem", "key": "%s/%s.key", "ca": "%s/ca.pem"}' \
  "$certs" "$1" "$certs" "$1" "$certs"; }
# The rover answers only the ground (and, in this simulation, the operator who advances its manual
# sol clock), though the CA signs other certificates too.
roverd_tls=$(tls roverd-server | sed 's|}$|, "allowed_clients": ["groundd", "ops"]}|')

echo "== the simulated world: a truth drawn from data/testbed (seed 5) =="
$vgm simulate data/testbed --out "$work/world" --seed 5 | head -1
$build/hw/vgm-testbed data/testbed --truth "$work/world" --seed 5 --joint-speed 3 \
  --tls-cert "$certs/testbed-server.pem" --tls-key "$certs/testbed-server.key" \
  --tls-ca "$certs/ca.pem" >"$work/testbed.log" 2>&1 &
pids+=($!)
line=$(ready "$work/testbed.log") || exit 1
modbus_port=$(field modbus "$line" | sed 's/.*://')
camera=$(field grpc "$line")

# Tokens are random per run; the ground keeps only their hashes.
token() { head -c 16 /dev/urandom | od -An -tx1 | tr -d ' \n'; }
sha() { printf '%s' "$1" | sha256sum | cut -d' ' -f1; }
science=$(token); planner=$(token); viewer=$(token)
cat >"$work/ground.json" <<JSON
{
  "listen": "127.0.0.1:0",
  "database": "ground.db",
  "nominal": "$PWD/data/testbed",
  "rover": "ROVER",
  "rover_id": "testbed-spirit",
  "tls": $(tls groundd-server),
  "rover_tls": $(tls groundd),
  "users": [
    {"name": "sci", "role": "science", "token_sha256": "$(sha "$science")"},
    {"name": "rp", "role": "planner", "token_sha256": "$(sha "$planner")"},
    {"name": "obs", "role": "viewer", "token_sha256": "$(sha "$viewer")"}
  ],
  "calibration": {"grid": "$PWD/data/testbed/grid.json"},
  "downlink": {"poll_ms": 500}
}
JSON
$build/server/vgm-groundd "$work/ground.json" --keygen >/dev/null

sed -e "s|\"port\": 5020|\"port\": $modbus_port|" -e "s|127.0.0.1:50062|$camera|" \
    -e 's|"listen": "127.0.0.1:50061"|"listen": "127.0.0.1:0"|' \
    -e 's|"manual": false, "first_sol": 0|"manual": true, "first_sol": 1|' \
    -e "s|\"../data/testbed/arm.json\"|\"$PWD/data/testbed/arm.json\"|" \
    -e 's|"max_joint_step_rad": 1.5|"max_joint_step_rad": 2.5|' \
    -e "s|\"listen\": \"127.0.0.1:0\",|\"listen\": \"127.0.0.1:0\", \"tls\": $roverd_tls,|" \
    -e "s|\"timeout_ms\": 10000}|\"timeout_ms\": 10000, \"tls\": $(tls roverd)}|" \
    deploy/rover.json >"$work/rover.json"
$build/rover_daemon/vgm-roverd "$work/rover.json" >"$work/roverd.log" 2>&1 &
pids+=($!)
line=$(ready "$work/roverd.log") || exit 1
rover=$(field grpc "$line")
sed -i "s|\"ROVER\"|\"$rover\"|" "$work/ground.json"
$build/server/vgm-groundd "$work/ground.json" >"$work/groundd.log" 2>&1 &
pids+=($!)
export VGM_SERVER
line=$(ready "$work/groundd.log") || exit 1
VGM_SERVER=$(field grpc "$line")
ctl=$build/ground_client/vgmctl
as() { local t=$1; shift; VGM_TOKEN=$t $ctl "$@"; }
echo "testbed modbus :$modbus_port, cameras $camera; vgm-roverd $rover; vgm-groundd $VGM_SERVER" \
  "(every gRPC link mutual TLS, certificates in $certs)"

# Syncs until plan SEQ has executed and been observed; fails if the rover refused it.
await() {
  for _ in $(seq 1 900); do
    state=$(as "$viewer" --json timeline | python3 -c "
import json, sys
for p in json.load(sys.stdin).get('plans', []):
    if int(p.get('sequence', 0)) == $1:
        done = p.get('state') in ('executed', 'rejected', 'aborted')
        seen = p.get('kind') != 'move' or p.get('achieved_px', -1) >= 0 or p.get('state') != 'executed'
        print(p.get('state') if done and seen else 'waiting')")
    case $state in
      executed) return 0 ;;
      rejected | aborted)
        as "$viewer" timeline
        echo "stack: plan $1 was $state (see the rover's reason above)" >&2
        return 1 ;;
    esac
    as "$viewer" sync >/dev/null
    sleep 0.5
  done
  echo "stack: plan $1 did not finish" >&2
  return 1
}
sequence() { python3 -c "import json,sys; print(json.load(sys.stdin)['plan']['sequence'])"; }
rock=0.84,-0.13,0.04  # where the rock is (rover frame, m): known only to the simulation
# The simulation's verdict: how far the fiducial truly is from the rock.
true_miss() {
  $ctl sim-truth --testbed "$camera" | tail -1 | python3 -c "
import sys
t = [float(x) for x in sys.stdin.read().split(',')]
r = [float(x) for x in '$rock'.split(',')]
print('the simulation says: the fiducial is %.3f mm from the rock' % (1000 * sum((a - b) ** 2 for a, b in zip(t, r)) ** 0.5))"
}
# Proposals JSON on stdin; algorithm $1, or "best": the proposal with a joint command and the
# lowest predicted residual. Prints "id algorithm predicted_mm".
proposal_of() {
  python3 -c "
import json, sys
ps = [p for p in json.load(sys.stdin)['proposals'] if p.get('q_rad')]
if '$1' != 'best': ps = [p for p in ps if p['algorithm'] == '$1']
if not ps: sys.exit('stack: no proposal with a joint command')
p = min(ps, key=lambda p: p.get('predicted_residual_mm', 0))
print(p['id'], p['algorithm'], '%.3f' % p.get('predicted_residual_mm', 0))"
}

echo
echo "== sol 1: the calibration sweep (every grid point, imaged) =="
seq1=$(as "$planner" --json calibrate --sol 1 --reason "post-landing calibration" | sequence)
as "$viewer" watch "$seq1"
await "$seq1"
as "$viewer" sync

echo
echo "== the science team designates a rock (its pixels as the cameras see it) =="
left=$(printf 'x,y,z\n%s\n' "$rock" | $vgm camera project "$work/world/truth/left.cahvore" | tail -1)
right=$(printf 'x,y,z\n%s\n' "$rock" | $vgm camera project "$work/world/truth/right.cahvore" | tail -1)
as "$science" designate "rock 1" --left "$left" --right "$right"
target=$(as "$viewer" --json targets | python3 -c "import json,sys; print(json.load(sys.stdin)['targets'][-1]['id'])")
echo
# One sol: propose, the planner approves the proposal of algorithm $3 ("best": the lowest
# predicted residual), the rover executes, the downlink shows where the fiducial went.
move_sol() {
  local sol=$1 reason=$2 proposals chosen id sequence_no
  proposals=$(as "$science" --json propose "$target")
  as "$viewer" proposals "$target"
  chosen=$(proposal_of "$3" <<<"$proposals")
  read -r id algorithm predicted <<<"$chosen"
  echo "planner approves proposal $id: $algorithm, predicted residual $predicted mm ($reason)"
  $ctl sim-advance-sol --rover "$rover" 1
  sequence_no=$(as "$planner" --json approve "$id" --sol "$sol" --reason "$reason" | sequence)
  await "$sequence_no"
  as "$viewer" timeline | tail -1
  echo "predicted $predicted mm; $(true_miss)"
}

echo "== sol 2: proposals, one per algorithm with its predicted residual; the rover planner"
echo "   approves the lowest; the rover executes; the downlink shows where the fiducial went =="
move_sol 2 "lowest predicted residual" best
echo
echo "== sol 3: online $algorithm, with the executed pose as one more observation =="
move_sol 3 "online refinement" "$algorithm"

echo
echo "== the sol timeline =="
as "$viewer" timeline
echo
echo "== the target's history =="
as "$viewer" history "$target"
echo
echo "stack: databases and logs in $work (ground.db, rover.db, *.log)"
if [ "$keep" = 1 ]; then
  printf 'export VGM_SERVER=%s VGM_TLS_CA=%s VGM_TLS_CERT=%s VGM_TLS_KEY=%s\nSCIENCE=%s\nPLANNER=%s\nVIEWER=%s\n' \
    "$VGM_SERVER" "$VGM_TLS_CA" "$VGM_TLS_CERT" "$VGM_TLS_KEY" "$science" "$planner" \
    "$viewer" >"$work/tokens.env"
  echo
  echo "stack: running until Ctrl-C. Open the review client as the planner (or \$SCIENCE, \$VIEWER):"
  echo "  . $work/tokens.env; VGM_TOKEN=\$PLANNER $build/ground_client/vgm-review --server \$VGM_SERVER"
  echo "  or a sheet: VGM_TOKEN=\$VIEWER $build/ground_client/vgm-review --server \$VGM_SERVER --sheet $target --out sheet.png"
  while true; do sleep 3600; done
fi
