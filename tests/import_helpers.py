"""Helpers of the import tests: a case naming an imported structure, and modes written beside
exported matrices (the modal route's "Nastran" modes, from an independent solve)."""
import types
from pathlib import Path

import numpy as np
import scipy.sparse.linalg as spla

from fem_models.io.writers import write_modes_op4
from verification.cases import load_case_file

from .toml_text import dumps, embedded_case_doc


def imported_case_file(name: str, structure_file, path, *, quick: bool) -> object:
    """Write the embedded case ``name`` with its structure replaced by ``structure_file`` (and the
    mesh-size overrides removed: an imported model has none); returns the loaded case."""
    doc = embedded_case_doc(name)
    doc["quick"].pop("maxh", None)
    doc.get("analysis", {}).pop("maxh", None)
    native = doc["hardware"]["structure"]
    doc["hardware"]["structure"] = {"file": str(structure_file), "patch_model": native.get("patch_model", "rigid")}
    for key in ("boundary", "payload"):          # a free (flight) case stays free, with its payload
        if key in native:
            doc["hardware"]["structure"][key] = native[key]
    doc["name"] = f"{name}-imported"
    path.write_text(dumps(doc), encoding="utf-8")
    return load_case_file(path)


def independent_modes(system, k, sigma=-25.0 * (2 * np.pi) ** 2, seed=7):
    """k lowest eigenpairs by eigsh with its own shift and a random start (not the project's)."""
    K, M = system.K.tocsc(), system.M.tocsc()
    v0 = np.random.default_rng(seed).standard_normal(K.shape[0])
    w2, V = spla.eigsh(K, k=k, M=M, sigma=sigma, which="LM", v0=v0)
    o = np.argsort(w2)
    w2, V = w2[o], V[:, o]
    V /= np.sqrt(np.einsum("ij,ij->j", V, M @ V))
    w2[np.abs(w2) < 1e-6] = 0.0          # the gimbal modes: exactly zero, as Nastran prints ~1e-9
    return w2, V


def add_modes(directory, system, k, *, units, scale_E=1.0, scale_phi=1.0, angle_points=True):
    """Write modes of ``system`` (optionally of a stiffer structure, or mis-normalised) beside the
    exported matrices and an interface ``interface_modes.toml`` naming them."""
    d = Path(directory)
    sysm = system
    if scale_E != 1.0:
        sysm = types.SimpleNamespace(K=system.K * scale_E, M=system.M)
    w2, V = independent_modes(sysm, k)
    p = write_modes_op4(d, system, w2, V * scale_phi, units=units)
    text = (d / "interface.toml").read_text()
    text = text.replace('stiffness = "KGG"', 'stiffness = "KGG"\nmodes = "modes.op4"\nmodes_dofmap = "modes_dofmap.csv"')
    if angle_points:
        for e, ap in p["angle_points"].items():
            text = text.replace(f'engine = "{e}"', f'engine = "{e}"\nangle_points = [{ap[0]}, {ap[1]}]')
    (d / "interface_modes.toml").write_text(text)
    return d / "interface_modes.toml"
