# `python -m stages.NAME --help`: the stage's own description (the first paragraph of its module
# docstring, given by the `stage_help` resolver that stages/_common.py stage_main registers),
# then Hydra's usual help: the config groups and the composed config.
app_name: ${hydra.job.name}
header: |
  ${stage_help:}

  ${hydra.help.app_name} is a Hydra app: `python -m stages.${hydra.job.name} [key=value ...] [-m] [--cfg job]`.
footer: |
  Use --hydra-help to view Hydra's own flags; docs/developing.md, "Config", for the rules of conf/.
template: |
  ${hydra.help.header}
  == Configuration groups ==
  Compose your configuration from those groups (group=option)

  $APP_CONFIG_GROUPS

  == Config ==
  Override anything in the config (foo.bar=value)

  $CONFIG

  ${hydra.help.footer}
