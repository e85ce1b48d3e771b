#!/bin/bash
# One cosim run over the nodes of a Slurm allocation: a `cosim host` agent on every node
# (its cores as workers), and the coordinator, on the batch node, connected to all of them
# over mutual TLS. Submit from the directory holding the certificates (see docs/hosts.md):
#
#   sbatch --nodes=4 examples/slurm/cosim.sbatch --preset paper
#
# Every argument is passed to `cosim run`. Needs, on every node: the cosim binary built with
# `--features hosts` ($COSIM), and in this directory: ca.pem; NODE.pem and NODE.key for each
# node (a certificate for its address, subjectAltName=IP:ADDR); coordinator.pem and
# coordinator.key. The agents refuse to start without authentication (--require-auth).
#SBATCH --job-name=cosim
#SBATCH --ntasks-per-node=1
#SBATCH --exclusive
#SBATCH --time=04:00:00
set -euo pipefail

COSIM=${COSIM:-$HOME/cosim/target/release/cosim}
PORT=${COSIM_PORT:-7447}
HERE=$(pwd)
OUT=${COSIM_OUT:-run-$SLURM_JOB_ID}

# The address a node is reached at (its first), bracketed if it is IPv6.
address() { getent hosts "$1" | awk '{ a = $1; if (a ~ /:/) a = "[" a "]"; print a; exit }'; }

# Each node's agent config: its certificate, the CA, mutual TLS.
for node in $(scontrol show hostnames "$SLURM_JOB_NODELIST"); do
  cat > "$HERE/host-$node.json5" <<JSON
{ transport: { link: { tls: {
  root_ca_certificate: "$HERE/ca.pem",
  listen_certificate: "$HERE/$node.pem",
  listen_private_key: "$HERE/$node.key",
  enable_mtls: true,
} } } }
JSON
done

# One agent per node, named after it, listening on its own address only. The agents stop
# when the job ends (scancel, or the coordinator's exit below).
srun --ntasks-per-node=1 --kill-on-bad-exit=1 bash -c '
  node=$(hostname -s)
  addr=$(getent hosts "$node" | awk "{ a = \$1; if (a ~ /:/) a = \"[\" a \"]\"; print a; exit }")
  exec "$0" host --listen "tls/$addr:$1" --name "$node" --zenoh-config "$2/host-$node.json5" --require-auth
' "$COSIM" "$PORT" "$HERE" &
agents=$!
trap 'kill "$agents" 2>/dev/null || true' EXIT

# The coordinator: no local workers (its node's cores are its agent's), every agent
# connected; it waits up to --host-timeout for them to come up.
connect=()
for node in $(scontrol show hostnames "$SLURM_JOB_NODELIST"); do
  connect+=("\"tls/$(address "$node"):$PORT\"")
done
cat > "$HERE/coordinator.json5" <<JSON
{ connect: { endpoints: [$(IFS=,; echo "${connect[*]}")] },
  transport: { link: { tls: {
    root_ca_certificate: "$HERE/ca.pem",
    connect_certificate: "$HERE/coordinator.pem",
    connect_private_key: "$HERE/coordinator.key",
    enable_mtls: true,
} } } }
JSON
"$COSIM" run --workers 0 --hosts "$HERE/coordinator.json5" --host-timeout 120000 --out "$OUT" "$@"
