#!/usr/bin/python3
"""snakemake --cluster submit command: sbatch one jobscript with the rule's resources.

Prints the Slurm job id (what snakemake passes to status.py and scancel) and records the job's
outputs in .snakemake/slurm-jobs/<id>.json, so status.py can decide about a job that Slurm has
already forgotten (no accounting database). Extra sbatch options: $SHEARCELL_SBATCH_ARGS
(e.g. "--partition=long --account=me").
"""
import json
import os
import shlex
import subprocess
import sys

from snakemake.utils import read_job_properties

jobscript = sys.argv[-1]
props = read_job_properties(jobscript)
res = props.get("resources", {})
rule = props.get("rule", "job")
wild = "-".join(str(v) for v in props.get("wildcards", {}).values())
logs = os.path.join("results", "slurm-logs")
os.makedirs(logs, exist_ok=True)
cmd = ["sbatch", "--parsable", "--requeue",
       f"--job-name=sc-{rule}-{wild}"[:128],
       f"--cpus-per-task={props.get('threads', 1)}",
       f"--mem={res.get('mem_mb', 2000)}M",
       f"--time={res.get('runtime', 60)}",
       "--signal=B:TERM@120",
       f"--output={logs}/{rule}-%j.out",
       *shlex.split(os.environ.get("SHEARCELL_SBATCH_ARGS", "")),
       jobscript]
out = subprocess.run(cmd, check=True, stdout=subprocess.PIPE, text=True).stdout.strip()
jobid = out.split(";")[0]
record = os.path.join(".snakemake", "slurm-jobs")
os.makedirs(record, exist_ok=True)
with open(os.path.join(record, jobid + ".json"), "w") as f:
    json.dump({"rule": rule, "output": props.get("output", []), "jobscript": jobscript}, f)
print(jobid)
