"""``masv import nastran|abaqus`` and ``masv export nastran|abaqus``: FE models in and out.

``masv import nastran --interface vehicle.toml -o model.npz`` reads the files the interface names
(:mod:`fem_models.io.interface`), converts to SI and writes the validated ``masv-femesh`` file a
case can name.  ``masv export nastran --case single-engine -o DIR [--units in-lbf-s] [--maxh H]``
meshes an embedded case's structure and writes it as Nastran bulk data + OP4 (or an Abaqus input
file + matrix files) with the interface description that imports it again.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from masv.validation import ValidationError

FORMATS = ("nastran", "abaqus")

IMPORT_DESCRIPTION = """\
What is read (the interface TOML names the files, units, clamp, gimbal and attach patches):

Nastran, solid route (CTETRA models with 3-DoF grids in basic): GRID (CP in basic or CORD2R),
  CTETRA (4 or 10 grids), MAT1; M and K from OP4 (the g-set with empty rotations, or 3 per grid,
  or rows named by a USET/EQEXIN OP2 or a grid,component CSV); modes from OP2 (OUGV1) or OP4.
Nastran, matrix route (any element set; taken for every other deck): g-set K and M in the grids'
  CD frames (OP4 KGG/MGG as OUTPUT4 writes them, or DMIG cards in a bulk file), before SPCs and
  MPCs; from the bulk data GRID (CP, CD), SPOINT, CORD1R/1C/1S and CORD2R/2C/2S (nested), RBE2
  (applied here), SPC1/SPC with zero values (the case control's SPC = n set); element cards
  CQUAD4, CTRIA3, CBAR, CBEAM, CROD are only drawn (their matrices are in K and M). The g-set
  order is ids ascending (Nastran) or the GRID and SPOINT cards' order (MYSTRAN), the one K's rigid-body
  check accepts. Massless DoF (rotations of lumped bar/shell mass, massless grids, scalar points)
  are condensed exactly; a condensed DoF with mass is refused. A patch may be one grid
  (grid = N: a gimbal or attach point with its 6 DoF, e.g. an RBE2's independent grid, with or
  without a CONM2). Refused with the card named: RBE3, RBAR, RBE1, RROD, RSPLINE, MPC, SPCD,
  SUPORT, INCLUDE (merge the files).
Nastran, Craig-Bampton component (model.component = "craig-bampton"): MAA/KAA from OP4 (names
  model.mass/model.stiffness) over whole b-set grids (6 components each, in their CD frames) and
  the q-set's fixed-interface modes (mass-normalised, on SPOINTs); their DoF list model.dofmap
  (USET OP2, set "a", or a grid,component CSV with component 0 for scalar points, required); the
  bulk data with the b-set GRIDs, their coordinate systems and the SPOINTs. Every b-set grid is in
  a patch (clamp or vehicle interface, gimbal, attachment; the clamp's grids held in all 6).
  Checked as pyyeti's cbcheck: rigid-body-free b-set stiffness, K_bq = 0, K_qq diagonal, M_qq = I,
  a body's rigid-body mass. The q-set is used three modes per modal node: a size that is not a
  multiple of 3 loses its highest 1-2 modes.
Abaqus: *NODE, *ELEMENT (C3D4/C3D10), *NSET, *ELSET, *MATERIAL with *ELASTIC and *DENSITY; M and K from *MATRIX OUTPUT
  (FORMAT=COORDINATE) .mtx files.
"""


def add_parsers(sub) -> None:
    """Register the ``import`` and ``export`` subcommands on an argparse sub-parser group."""
    from fem_models.io.units import UNIT_SYSTEMS

    import argparse
    s = sub.add_parser("import", help="import a Nastran or Abaqus FE model (with its interface TOML) into a .npz mesh",
                       description=IMPORT_DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter)
    s.add_argument("format", choices=FORMATS)
    s.add_argument("--interface", required=True, help="interface description TOML (units, clamp, gimbals, attachments)")
    s.add_argument("--hardware", help="hardware TOML: check the patch centroids against its gimbal and attach points")
    s.add_argument("-o", "--out", required=True, help="output masv-femesh .npz file")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_import)

    s = sub.add_parser("export", help="export an embedded case's FE model to Nastran (bulk + OP4) or Abaqus (.inp + .mtx)")
    s.add_argument("format", choices=FORMATS)
    s.add_argument("--case", required=True, help="embedded case name (see `masv cases`); one case (a repeated "
                                                 "--case is refused)")
    s.add_argument("-o", "--out", required=True,
                   help="output directory: new, empty or one masv export wrote (replaced once the new files are "
                        "complete); a directory of the user's is refused before the work")
    s.add_argument("--force", action="store_true",
                   help="write into a directory masv did not write: its files are added, no other file is "
                        "touched, and a file of the same name (model.bdf, interface.toml) is refused")
    s.add_argument("--units", default="SI", choices=sorted(UNIT_SYSTEMS), help="unit system of the written files")
    s.add_argument("--maxh", type=float, default=None,
                   help="mesh size override, m (finite, positive, and a mesh within the FE limit of 150,000 DoF)")
    s.add_argument("--field", default="large", choices=("large", "free"), help="Nastran GRID field format")
    s.set_defaults(func=cmd_export)


def _femesh_is_ours(path) -> bool:
    """Whether ``path`` is a masv-femesh ``.npz`` (a file :func:`fem_models.mesh.save_mesh` wrote)."""
    from fem_models.mesh import FORMAT_NAME

    try:
        with np.load(path, allow_pickle=False) as d:
            return "format_name" in d.files and str(d["format_name"]) == FORMAT_NAME
    except (OSError, ValueError, KeyError):
        return False


def cmd_import(args) -> int:
    from fem_models.hardware import load_hardware
    from fem_models.io.assemble import import_model
    from fem_models.io.interface import load_interface
    from fem_models.mesh import save_mesh

    from .commands_common import check_output_file

    interface = load_interface(args.interface)
    if interface.format != args.format:
        raise ValidationError("format", f"the interface describes a {interface.format!r} model, the command says {args.format!r}")
    inputs = {"--interface": args.interface, "--hardware": args.hardware}
    inputs.update({f"model.{k}": v for k, v in interface.model.items() if isinstance(v, Path)})
    # before the import: never replace an input or a file of the user's (only a masv-femesh file masv wrote)
    check_output_file(args.out, "-o/--out", inputs, suffix=".npz", ours=_femesh_is_ours)
    hardware = load_hardware(args.hardware) if args.hardware else None
    mesh = import_model(interface, hardware=hardware)
    path = save_mesh(mesh, args.out)
    info = {"file": str(path), "nodes": mesh.n_nodes, "dofs": mesh.n_dofs, "mass_kg": mesh.total_mass(),
            "node_sets": {k: int(v.nodes.size) for k, v in mesh.node_sets.items()}, "units_read": interface.units.describe()}
    route = {k: mesh.provenance[k] for k in ("gset", "rbe2", "spc", "singular_mass", "condensed",
                                               "single_grid_interfaces", "craig_bampton", "q_set") if k in mesh.provenance}
    info.update(route)
    if args.json:
        print(json.dumps(info, indent=2))
    else:
        print(f"imported {mesh.n_nodes} nodes ({mesh.n_dofs} DoF), mass {info['mass_kg']:.6g} kg, "
              f"{len(mesh.node_sets)} patches -> {path}\n  units: {info['units_read']}")
        for k, v in route.items():
            print(f"  {k.replace('_', ' ')}: {v}")
    return 0


def cmd_export(args) -> int:
    from fem_models.io.writers import write_abaqus, write_nastran
    from fem_models.structures import build_structure

    from .cases import load_case

    from .commands_common import check_export
    from .report.publish import publish_tree

    case = load_case(args.case[0] if isinstance(args.case, list) else args.case)
    check_export(args, case)                      # also in the command line's validation pass
    if case.hardware.structure.imported:          # an imported model goes out as it came in
        from fem_models.io.assemble import imported_structure
        mesh = imported_structure(case.hardware.structure.file, case.hardware)
    else:
        mesh = build_structure(case.hardware, maxh=args.maxh)
    written = {}

    def build(d):
        if args.format == "nastran":
            written.update(write_nastran(mesh, d, units=args.units, field=args.field, boundary=case.hardware.boundary))
        else:
            written.update(write_abaqus(mesh, d, units=args.units, boundary=case.hardware.boundary))

    out = publish_tree(args.out, build, kind="export", force=args.force)
    print(f"exported {case.name} ({mesh.n_nodes} nodes, {mesh.n_dofs} DoF) in {args.units}:")
    for k, v in written.items():
        print(f"  {k}: {out / v.name}")
    return 0
