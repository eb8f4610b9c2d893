"""The slip-free physics and the paper's controller: parameters, curves, speed targets, the
analytic model, the controller, the Coulomb estimate, metrics and the trajectory record.

numpy, scipy and python-control only: this layer imports neither MuJoCo nor matplotlib
(``tests/core/test_imports.py`` checks it with both blocked).
"""
