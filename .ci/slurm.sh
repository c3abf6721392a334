#!/usr/bin/env bash
# Installs Slurm (Debian's slurm-wlm) and munge, for the tests that run jobs through a real
# scheduler (tests/jobs/test_slurm_launcher.py, tests/service/test_api_slurm.py). It only installs:
# each test module starts its own private single-node cluster (tests/support/slurm_cluster.py), with its
# own munge key, ports and state under a scratch folder, and stops it afterwards.
# Needs root and Debian packages; does nothing when both are installed already.
set -euo pipefail

if command -v slurmctld >/dev/null && command -v slurmd >/dev/null && command -v munged >/dev/null; then
    exit 0
fi
if [ "$(id -u)" != 0 ]; then
    echo ".ci/slurm.sh: needs root (apt-get; the tests start slurmctld and slurmd as root)" >&2
    exit 1
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq slurm-wlm munge >/dev/null
# The packages' scripts cannot start services without systemd; the tests start the daemons by hand.
slurmctld -V
