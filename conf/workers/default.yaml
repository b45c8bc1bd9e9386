# @package _global_
# How many worker processes run the seeds of a stage (stages/_parallel.py; docs/developing.md,
# "Parallel seeds"). Not a DVC dependency, and never written into an artifact: the artifacts
# are byte-identical whatever these values (tests/stages/test_parallel.py), so changing them
# reruns nothing. `make repro WORKERS=1` (the DATLAN_WORKERS environment variable) or
# `python -m stages.NAME ... workers.n_workers=1` choose the count.
workers:
  # null: every core this process may run on (os.sched_getaffinity); the reference machine has 2.
  n_workers: ${oc.decode:${oc.env:DATLAN_WORKERS,null}}
  # fork: a worker inherits the stage's imports and loaded numba kernels (measured in
  # docs/developing.md: spawn pays the imports again in every worker).
  start_method: fork
