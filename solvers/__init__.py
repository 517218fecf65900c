"""What a part does: FE of CCMs, the DSNM, the wing FE, studies, calibration and diagnosis.

Imports ``geometry`` only for types and meshes; never imports ``workbench`` or viser.
"""
