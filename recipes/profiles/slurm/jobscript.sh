#!/bin/bash
# properties = {properties}
# Slurm batch script of one snakemake job. A SIGTERM to this shell (sbatch --signal=B:TERM@120
# before the time limit) is passed on to every process of the job's process group, so a running
# simulation checkpoints and exits 75 instead of being killed when the limit hits.
trap 'trap "" TERM; kill -TERM 0' TERM
{exec_job} &
child=$!
wait $child
status=$?
while ((status > 128)) && kill -0 $child 2>/dev/null; do wait $child; status=$?; done
if ((status > 128)); then
  wait $child 2>/dev/null
  s=$?
  ((s != 127)) && status=$s
fi
exit $status
