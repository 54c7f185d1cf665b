"""Write a parsed case back as TOML text (the tests mutate parsed configs and write them again).

Every table is written inline (``hardware = { ... }``), which TOML allows for any nesting, so the
writer needs no section logic.  Floats are written with ``repr`` (``nan``, ``inf`` as TOML spells
them); strings as TOML basic strings.
"""
from __future__ import annotations

import json
import math

DELETE = object()


def value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{json.dumps(str(k))} = {value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"no TOML form for {type(v).__name__}")


def dumps(doc: dict) -> str:
    return "".join(f"{json.dumps(str(k))} = {value(v)}\n" for k, v in doc.items())


def mutate(doc, path: tuple, new):
    """A deep copy of ``doc`` with the item at ``path`` (keys and list indices) replaced by
    ``new`` (``DELETE`` removes it; a missing last key is added)."""
    import copy
    out = copy.deepcopy(doc)
    node = out
    for k in path[:-1]:
        node = node[k]
    if new is DELETE:
        del node[path[-1]]
    elif isinstance(node, list) and path[-1] == len(node):
        node.append(new)
    else:
        node[path[-1]] = new
    return out


def embedded_case_doc(name: str) -> dict:
    """An embedded case's TOML as a dict, with its hardware written out as a full ``[hardware]``
    table (what a user's edited copy holds), so that every hardware field can be mutated."""
    import tomllib

    from fem_models.configs import config_path
    from verification.cases import CASE_DIR

    doc = tomllib.loads((CASE_DIR / f"{name}.toml").read_text(encoding="utf-8"))
    if isinstance(doc.get("hardware"), str):
        doc["hardware"] = tomllib.loads(config_path(doc["hardware"]).read_text(encoding="utf-8"))
    return doc
