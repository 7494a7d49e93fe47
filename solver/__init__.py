"""fluidbed: LES lattice-Boltzmann + soft-sphere DEM simulator of solid-liquid fluidized beds.

Reproduces Kroll-Rabotin et al., "LES of a solid-liquid fluidized bed using the
lattice-Boltzmann method and a soft-sphere collision model". The model spec is
``physics.md`` (shared with the team); every module cites the section it implements.
"""

__version__ = "0.1.0"
