"""The rotor: Timoshenko beam finite elements, rigid disks, linear bearings, static deflection."""
from frbenv.rotor.fe import (DOF_PER_NODE, Rotor, Section, StaticSolution, assemble, cowper_shear_factor,
                             disk_matrices, element_matrices, linear_bearing_matrices, section,
                             static_deflection)

__all__ = ["DOF_PER_NODE", "Rotor", "Section", "StaticSolution", "assemble", "cowper_shear_factor",
           "disk_matrices", "element_matrices", "linear_bearing_matrices", "section", "static_deflection"]
