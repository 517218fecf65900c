"""What a part is: parametric CCM solids, their meshes, compliant-joint values and the wing layout.

Imports nothing from ``solvers`` or ``workbench``. SI units inside (m, kg, rad);
degrees and millimetres only at the edges (GUI, CLI, file formats that say so).
"""
