"""The branch on a law's index, ``LAW_ID``: the template of
:func:`glass_guidance.laws.dispatch.law_dispatch`.

Its bindings are the table's law kernels (``LAW0``, ``LAW1``, ...) and, after them, the text of
``LAW_ID`` itself (:func:`~glass_guidance.laws.dispatch.dispatch_source`); nothing else is
compiled here. As it stands the module is valid Python and binds nothing.
"""

# >>> bindings (generated per law table; see glass_guidance.laws.dispatch.law_dispatch)
CACHE = False
# <<< bindings
