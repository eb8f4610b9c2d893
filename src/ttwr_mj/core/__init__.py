"""The slip-free physics and the paper's controller: parameters, curves, speed targets, the
analytic model, the controller, the Coulomb estimate, metrics and the trajectory record.

numpy and scipy only: this layer imports neither MuJoCo nor matplotlib
(an import-linter contract, checked by ``tests/test_house.py``).
"""
