# The MLflow registry: one experiment for pretraining, one registered model per component.
registry:
  experiment: lit-switch-pretrain   # the experiment holding one run per trained component
  prefix: lit-switch-               # registered model name = prefix + component (lit-switch-gcbc)
  alias: pretrained                 # alias moved to each new pretrained version (models:/lit-switch-gcbc@pretrained)
