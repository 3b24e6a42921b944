#!/usr/bin/python3
"""snakemake --cluster-status for Slurm without accounting: prints running, success or failed.

The state comes from `scontrol show job` (or `squeue` as a fallback). A job Slurm no longer
knows (it forgets finished jobs after MinJobAge, and there is no sacct) counts as success when
every output recorded by submit.py exists, else failed. A controller that does not answer
counts as running (the next poll asks again) rather than failing a healthy job.
"""
import json
import os
import subprocess
import sys

RUNNING = {"PENDING", "RUNNING", "CONFIGURING", "COMPLETING", "SUSPENDED", "REQUEUED",
           "REQUEUE_FED", "REQUEUE_HOLD", "RESIZING", "SIGNALING", "STAGE_OUT", "STOPPED",
           "RESV_DEL_HOLD", "SPECIAL_EXIT"}
FAILED = {"FAILED", "CANCELLED", "TIMEOUT", "NODE_FAIL", "OUT_OF_MEMORY", "BOOT_FAIL",
          "DEADLINE", "PREEMPTED", "REVOKED"}


def slurm_state(jobid):
    """The job's state, None if Slurm does not know the job, 'UNKNOWN' if Slurm did not answer."""
    p = subprocess.run(["scontrol", "show", "job", "-o", jobid], stdout=subprocess.PIPE,
                       stderr=subprocess.PIPE, text=True)
    if p.returncode == 0 and "JobState=" in p.stdout:
        return p.stdout.split("JobState=", 1)[1].split()[0]
    if "Invalid job id" not in p.stderr:
        return "UNKNOWN"
    q = subprocess.run(["squeue", "-h", "-j", jobid, "-o", "%T"], stdout=subprocess.PIPE,
                       stderr=subprocess.DEVNULL, text=True)
    return q.stdout.split()[0] if q.returncode == 0 and q.stdout.strip() else None


def main():
    jobid = sys.argv[1]
    state = slurm_state(jobid)
    if state == "COMPLETED":
        return "success"
    if state in FAILED:
        return "failed"
    if state is None:
        try:
            with open(os.path.join(".snakemake", "slurm-jobs", jobid + ".json")) as f:
                outputs = json.load(f)["output"]
        except (OSError, ValueError, KeyError):
            return "failed"
        return "success" if all(os.path.exists(o) for o in outputs) else "failed"
    return "running"


if __name__ == "__main__":
    print(main())
