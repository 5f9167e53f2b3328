"""One module per thesis study, named like its notebooks (``chN_<study>``): the runs, the
cached training and the tables a study's notebooks call. Each builds on the science
packages (``models``, ``envs``, ``data``, ``world_models``, ``agents``, ``training``) and
never on the batch runner."""
