"""What an analysis is: the ``Analysis`` every renderer reads, and the pieces it is built from.

``analysis`` (the result type: phases, model, shares, Table 1, the residual loop's result),
``intervals`` (each share's interval over the modelling choices), ``closure`` (the paper's
bag-closing UA, bounded), ``quality`` (the data-quality notes).
"""
