"""thesis_lib: the tested library behind the thesis-workbook notebooks.

Layout (one concept per module):

- ``paths``     where the repository, data and outputs live
- ``params``    the parameters every notebook takes, and their validation
- ``budgets``   smoke / small / full presets per experiment
- ``registry``  every thesis artefact (table or figure) and the notebook that makes it
- ``workbook``  the object a notebook works through: validated parameters, outputs, claims
- ``thesis``    the thesis' published numbers (``data/thesis/*.csv``)
- ``tables``    our results beside the thesis' numbers
- ``claims``    the thesis' qualitative claims as checks on our results
- ``agents``    the agents of the thesis (Tables 4.1, 7.2) and the adaptive horizon (Table 7.1)
- ``batch``     the batch runner behind ``python -m thesis_lib.run``
"""

__version__ = "0.1.0"
