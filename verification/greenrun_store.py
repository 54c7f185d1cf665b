"""The completed simulations of a Green Run kept on disk, so that an interrupted run resumes.

The unit of work of ``masv greenrun`` is one stepped-sine simulation: a case, a term (its nonlinear
elements) and a command amplitude (:func:`verification.greenrun.units`).  As each completes, its row
(:func:`verification.suite.nonlinear.run`'s, with the linearised Exudyn notch for the
amplitude-independent terms) is written as one JSON part file into a folder of masv's own
(:mod:`verification.checkpoint`: ``$XDG_CACHE_HOME/masv/greenruns/<key>``).  Numbers are written
as Python writes a float (``repr``: the shortest text that reads back as the same double; NaN as
``NaN``), so a row read back is the row computed, bit for bit, and the report of a resumed run has
the numbers of an uninterrupted one.

The key (:func:`greenrun_key`) is made of everything a simulation depends on: every case as written
(the V11 key document, :func:`verification.baseline.key_document`, with the whole ``[analysis]``
and ``[quick]`` tables as written and the settings they give), the case names in their order, the
nonlinear elements (their values and, for a file, its bytes), the actuator, the amplitudes, the
stepped sine and the code (:func:`verification.checkpoint.code_version`: the project's source and
the packages' versions).  A change of any of them is another key: nothing is reused across it.
A part that cannot be read, or whose case, term or amplitude is not the one asked for, is ignored
and that simulation runs again.

Test hook: ``MASV_TEST_GREENRUN_STOP_AFTER=K`` sends SIGKILL to this process after K parts are
written.
"""
from __future__ import annotations

import hashlib
import json
from pathlib import Path

from .checkpoint import PartStore, code_version, digest

FORMAT = "masv-greenrun-part"
VERSION = 1
STOP_ENV = "MASV_TEST_GREENRUN_STOP_AFTER"


def _case_document(case, quick: bool) -> dict:
    from .baseline import _canon, key_document

    written = case.written
    return {"key": key_document(case, quick), "analysis": _canon(written.get("analysis", {})),
            "quick": _canon(written.get("quick", {})) if quick else {}, "settings": _canon(case.settings(quick))}


def greenrun_key(cases, quick: bool, nonlinear, nonlinear_file, actuator: str, amplitudes, dwell: dict) -> str:
    """SHA-256 (hex) of what a Green Run's simulations depend on (module docstring).
    ``nonlinear_file``: the file the elements were read from, or None (the first case's)."""
    from .baseline import _canon

    doc = {"format": FORMAT, "version": VERSION, "quick": bool(quick),
           "cases": [{"name": c.name, **_case_document(c, quick)} for c in cases],
           "nonlinear": _canon(nonlinear),
           "nonlinear_file_sha256": (None if nonlinear_file is None
                                     else hashlib.sha256(Path(nonlinear_file).read_bytes()).hexdigest()),
           "actuator": actuator, "amplitudes": [repr(float(a)) for a in amplitudes],
           "dwell": {k: repr(v) for k, v in sorted(dwell.items())}, "code": code_version()}
    return digest(doc)


class GreenRunStore:
    """The kept simulations (rows) of one Green Run (``key``) under ``root``."""

    def __init__(self, key: str, root: Path | None = None, progress=None):
        self._store = PartStore("greenruns", key, root, stop_env=STOP_ENV)
        self.dir = self._store.dir
        self._say = progress or (lambda s: None)
        self._failed = False

    @staticmethod
    def _unit(case: str, term: str, amplitude: float) -> dict:
        return {"case": case, "term": term, "amplitude": repr(float(amplitude))}

    def _name(self, case: str, term: str, amplitude: float) -> str:
        return "sim-" + digest(self._unit(case, term, amplitude))[:24] + ".json"

    def get(self, case: str, term: str, amplitude: float) -> dict | None:
        """The kept row of this simulation, or None (not kept, unreadable or another unit's)."""
        p = self.dir / self._name(case, term, amplitude)
        try:
            doc = json.loads(p.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None
        ok = (isinstance(doc, dict) and doc.get("format") == FORMAT and doc.get("version") == VERSION
              and doc.get("unit") == self._unit(case, term, amplitude) and isinstance(doc.get("row"), dict)
              and doc["row"].get("amplitude_A") == float(amplitude))
        return doc["row"] if ok else None

    def put(self, case: str, term: str, amplitude: float, row: dict) -> None:
        """Keep one simulation's row (atomically).  A folder that cannot be written costs the
        resumption, not the run: it is said once, and the run goes on."""
        text = json.dumps({"format": FORMAT, "version": VERSION, "unit": self._unit(case, term, amplitude),
                           "row": row}, allow_nan=True, default=_plain)
        try:
            with self._store.write(self._name(case, term, amplitude)) as tmp:
                tmp.write_text(text + "\n", encoding="utf-8")
        except OSError as exc:
            if not self._failed:
                self._say(f"warning: the completed simulations cannot be kept in {self.dir} ({exc.strerror or exc}): "
                          "an interrupted run of this Green Run will start again from the beginning")
            self._failed = True

    def missing(self, units) -> list:
        """The ``units`` (``(case, term, amplitude)``) not kept."""
        return [u for u in units if self.get(*u) is None]

    def remove(self) -> None:
        self._store.remove()


def _plain(v):
    """numpy scalars and arrays as the Python numbers and lists they hold (exactly)."""
    import numpy as np

    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    raise TypeError(f"cannot keep a {type(v).__name__} in a Green Run part")
