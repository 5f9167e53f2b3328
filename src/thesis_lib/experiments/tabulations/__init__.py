"""The artefacts that only tabulate the library or the thesis, or draw a scripted scene: no
experiment of their own, so they share this package (their declarations in ``artefacts``,
their figures in ``plots``, the findings of Fig 2.3 and Eq. 7.6 in ``findings_*``)."""
