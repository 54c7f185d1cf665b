"""Bring your own vehicle: FE models in and out (Nastran bulk data + OP4/OP2, Abaqus input + .mtx).

* :mod:`.units` - unit systems of imported models and their factors to SI;
* :mod:`.interface` - the TOML interface description (units, clamp, gimbals, attachments);
* :mod:`.nastran`, :mod:`.abaqus` - readers of solid models (pyyeti, Exudyn's FEMinterface readers);
* :mod:`.gset`, :mod:`.matrix_route`, :mod:`.gset_mesh` - the Nastran matrix route for any element
  set (g-set KGG/MGG or DMIG, every coordinate system, RBE2, SPC, exact condensation of the
  massless DoF, single-grid interfaces);
* :mod:`.craig_bampton` - Craig-Bampton components (MAA/KAA, b-set and q-set) read and checked;
* :mod:`.assemble` - model + matrices + interface -> validated :class:`~fem_models.mesh.StructureMesh`;
* :mod:`.writers` - export a :class:`StructureMesh` to Nastran and Abaqus (round trips).
"""
