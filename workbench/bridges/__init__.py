"""The app's doors to ``geometry`` and ``solvers``, one module per thing bridged (no viser here).

common (optional imports), ccm (designs and solids), wing (layouts), dsnm (DSNM and wing-FE
runs, playback data), fe (CCM FE, compliant joint), study (study files, archive state, APOF),
recordings (recordings, fit, diagnosis), insight (importances, sensitivity). ``workbench.bridge`` re-exports all of them; the meshes and
colours the 3D views draw are in ``workbench.views``.
"""
