# Snakemake 7 profile for a Slurm cluster without an accounting database (no sacct):
#   snakemake -s recipes/Snakefile --profile recipes/profiles/slurm --config scale=paper bindir=...
# Jobs are submitted by submit.py (sbatch --requeue, resources of each rule: threads,
# mem_mb, runtime in minutes), polled by status.py (scontrol show job / squeue; a job that has
# left the controller's memory counts as done when its outputs exist), cancelled with scancel.
# A simulation stopped by SIGTERM (pre-emption, scancel --signal=TERM, or the time limit:
# sbatch --signal=B:TERM@120) checkpoints and exits 75; its job fails, snakemake resubmits it
# (restart-times) and the new job resumes from the checkpoint.
cluster: submit.py
cluster-status: status.py
cluster-cancel: scancel
jobscript: jobscript.sh
jobs: 100
restart-times: 3
latency-wait: 60
max-jobs-per-second: 5
max-status-checks-per-second: 2
local-cores: 1
keep-going: true
rerun-incomplete: true
printshellcmds: true
default-resources:
  - mem_mb=2000
  - runtime=60
