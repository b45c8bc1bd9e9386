# The profile (conf/profile/<name>.yaml) that `dvc repro` and plain `make repro` run.
# `make repro PROFILE=smoke` (python -m stages.repro --profile smoke) rewrites this line.
profile: default
