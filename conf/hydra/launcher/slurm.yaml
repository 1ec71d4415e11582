# One SLURM job per run, over hydra-submitit-launcher (a job array per launch).
#   python -m ablate_rl +sweep=<study> -m hydra/launcher=slurm [hydra.launcher.partition=...]
# Every key can be overridden on the command line (hydra.launcher.<key>=...); docs/slurm.md
# explains each one, time-outs, preemption and how to set account/qos.
defaults:
  - submitit_slurm

# -- resources of one run: one process, one torch thread (threads=1), one core
nodes: 1
tasks_per_node: 1
cpus_per_task: 1
gpus_per_node: ${slurm_gpus:${device}}  # 1 with device=cuda, none otherwise (device=auto: whatever the node has)
mem_gb: 4                 # a 1e6-transition walker replay buffer is ~0.25 GB; torch+MuJoCo ~1 GB
# time limit from the budget (src/ablate_rl/launch/slurm.py): steps / a per-algorithm rate, plus the
# evaluations, start-up and a 1.5x margin, in minutes, at least 5. Computed once per launch
# from the non-swept values of steps/algo/eval: sweeping steps or algo -> set it explicitly.
timeout_min: ${slurm_minutes:${steps},${algo.name},${eval.every},${eval.episodes}}

# -- where and how many
partition: null           # null: the cluster's default partition
array_parallelism: 64     # at most this many runs of the array at once (%64)
name: ablate_rl-${study}  # job name in squeue/sacct

# -- time-out and preemption: submitit sends USR2 signal_delay_s before the limit (and, where the
# cluster sends the job's --signal on preemption, when preempted); the launcher's checkpoint()
# then requeues the same job, and the run resumes from its last checkpoint in the same folder.
signal_delay_s: 120
max_num_timeout: 5        # requeues after a time-out (and after a preemption of a job < 50 min)

# -- submitit's pickles and the jobs' stdout/stderr logs, under the study folder (the analysis
# skips dot-folders)
submitit_folder: ${hydra.sweep.dir}/.submitit/%j

# shell lines run in the sbatch script before srun: one thread per BLAS/OpenMP pool
setup:
  - export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1
  - export MUJOCO_GL=${oc.env:MUJOCO_GL,disable}

# any other sbatch option, e.g. +hydra.launcher.additional_parameters.mail-type=END
additional_parameters:
  requeue: true           # let SLURM requeue the job on preemption/node failure (#SBATCH --requeue)
