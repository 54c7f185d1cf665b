"""Bring your own vehicle: FE models in and out (Nastran bulk data + OP4/OP2, Abaqus input + .mtx).

* :mod:`.units` - unit systems of imported models and their factors to SI;
* :mod:`.interface` - the TOML interface description (units, clamp, gimbals, attachments);
* :mod:`.nastran`, :mod:`.abaqus` - readers (pyyeti, Exudyn's FEMinterface readers);
* :mod:`.assemble` - solid mesh + matrices + interface -> validated :class:`~fem_models.mesh.StructureMesh`;
* :mod:`.writers` - export a :class:`StructureMesh` to Nastran and Abaqus (round trips).
"""
