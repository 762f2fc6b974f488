"""What each stage reads, resolved from the config once at the edge (``stages.resolve``).

Frozen dataclasses of plain values: the stages and the layers below them receive these, not the
OmegaConf tree. The fits' own settings (component sections, trainer) still travel as the config
they are logged as (``FitSpec.config``): that is what every registered version saves.
"""
