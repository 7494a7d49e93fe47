"""fluidbed: LES lattice-Boltzmann + soft-sphere DEM simulator of solid-liquid fluidized beds.

Reproduces Kroll-Rabotin et al., "LES of a solid-liquid fluidized bed using the
lattice-Boltzmann method and a soft-sphere collision model". The model it solves is
``docs/model.md``; every module cites the section it implements as ``docs/model.md §N``.
"""

__version__ = "0.1.0"
