#!/bin/bash
# Workers for a `spp serve` that runs elsewhere (a login node), submitted by
# hand as an array job: each array task is one `spp worker` on one CPU that
# runs jobs until the queue has been empty for SPP_IDLE seconds.
#
#   export SPP_WORKER_TOKEN=$(cat /path/to/data-dir/worker.token)
#   sbatch --array=1-20 deploy/slurm/spp-workers.sbatch http://login1:8080
#
# sbatch passes the environment on (its default --export=ALL), so the token
# reaches the tasks without appearing on any command line. SPP_BIN names the
# spp binary on the compute nodes (the server's build; default: spp on PATH).
# More CPUs per task run more jobs at once: --cpus-per-task=4 gives
# `--threads 4`, four jobs of one solver thread each.
#SBATCH --job-name=spp-worker
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --array=1-4
#SBATCH --time=08:00:00
#SBATCH --output=/tmp/spp-worker-%A_%a.out
#SBATCH --chdir=/tmp
set -euo pipefail
server=${1:?usage: sbatch [--array=1-N] spp-workers.sbatch http://HOST:PORT}
: "${SPP_WORKER_TOKEN:?export SPP_WORKER_TOKEN (the server's worker.token) before sbatch}"
exec "${SPP_BIN:-spp}" worker --server "$server" \
  --threads "${SLURM_CPUS_PER_TASK:-1}" --exit-when-idle "${SPP_IDLE:-300}"
