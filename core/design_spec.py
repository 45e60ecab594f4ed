"""The design spec (docs/design_spec.md): a JSON file → a keyframe recipe for core.design.

:func:`load_design_spec` reads the file strictly (:func:`core.reading.read_json`);
:func:`spec_to_sources` turns ``sources`` or the reference's ``source_points`` (B.9) into
:class:`core.design.Source` objects; :func:`spec_global` reads a whole-mesh ``global``
pattern. Values are validated by :mod:`core.design`; types here.
"""
from __future__ import annotations

import math

import numpy as np

from .errors import CWFError
from .reading import excerpt, read_json

__all__ = ["load_design_spec", "spec_to_sources", "spec_global", "spec_number"]

_SOURCE_KEYS = {"vertex", "face", "bary", "direction", "angle", "wavelength", "frequency",
                "amplitude", "radius", "distance"}
MAX_VALUE = 1e12


def load_design_spec(path):
    """Read a design spec into a dict; CWFError naming the file on bad JSON."""
    return read_json(path, "design spec")


def _is_number(v):
    return not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v) \
        and abs(v) <= MAX_VALUE


def spec_number(spec, keys, default, positive=True):
    """The first of ``keys`` present in ``spec`` as a finite float (> 0 if ``positive``)."""
    for k in keys:
        if k in spec:
            v = spec[k]
            if not _is_number(v) or (positive and v <= 0):
                raise CWFError(f"{k}: expected a number > 0, got {excerpt(v)}")
            return float(v)
    return default


def _src_from_reference(i, d):
    """design.json ``source_points`` entry → our keys (B.9)."""
    where = f"source_points[{i}]"
    for key in ("vert_id", "vector_magnitude", "vector_radiusAngle", "scalar_value"):
        if key not in d:
            raise CWFError(f"{where}: missing key '{key}'")
    mag = d["vector_magnitude"]
    if not _is_number(mag) or mag <= 0:
        raise CWFError(f"{where}.vector_magnitude: expected a number > 0, got {excerpt(mag)}")
    return {"vertex": d["vert_id"], "angle": d["vector_radiusAngle"],
            "wavelength": 2 * math.pi / mag, "amplitude": d["scalar_value"],
            "radius": d.get("effective_domain_radius", 0)}


def _check_types(i, d):
    for key, v in d.items():
        if key in ("direction", "bary"):
            ok = isinstance(v, list) and all(_is_number(c) for c in v)
        else:
            ok = _is_number(v)
        if not ok:
            raise CWFError(f"sources[{i}].{key}: expected "
                           f"{'a list of numbers' if key in ('direction', 'bary') else 'a finite number'}, "
                           f"got {excerpt(v)}")


def spec_to_sources(spec):
    """The :class:`~core.design.Source` list of a spec dict (``sources`` or the reference's
    ``source_points``)."""
    from .design import Source
    if "sources" in spec and "source_points" in spec:
        raise CWFError("spec: give either 'sources' or 'source_points', not both")
    if "source_points" in spec:
        raw = spec["source_points"]
        if not isinstance(raw, list):
            raise CWFError("source_points: expected a list")
        raw = [_src_from_reference(i, d if isinstance(d, dict) else {})
               for i, d in enumerate(raw)]
    else:
        if "sources" not in spec:
            raise CWFError("spec: no 'sources' list (nor 'source_points' or 'global'): "
                           "nothing to design")
        raw = spec.get("sources")
        if not isinstance(raw, list):
            raise CWFError("sources: expected a list of source objects")
    out = []
    for i, d in enumerate(raw):
        if not isinstance(d, dict):
            raise CWFError(f"sources[{i}]: expected an object")
        unknown = sorted(set(d) - _SOURCE_KEYS)
        if unknown:
            raise CWFError(f"sources[{i}]: unknown key {excerpt(unknown[0], 24)}")
        _check_types(i, d)
        d = dict(d)
        if "frequency" in d:
            if "wavelength" in d:
                raise CWFError(f"sources[{i}]: give wavelength or frequency, not both")
            f = d.pop("frequency")
            if f <= 0:
                raise CWFError(f"sources[{i}]: frequency: expected > 0, got {f!r}")
            d["wavelength"] = 2 * math.pi / f
        for key in ("wavelength", "amplitude"):
            if key not in d:
                raise CWFError(f"sources[{i}]: missing key '{key}'")
        for key in ("vertex", "face"):
            if key in d and d[key] != int(d[key]):
                raise CWFError(f"sources[{i}].{key}: expected an integer, got {d[key]!r}")
            if key in d:
                d[key] = int(d[key])
        out.append(Source(**d))
    return out


def spec_global(spec, n_vertices):
    """``global``: (wavelength, amplitude, field) for :func:`core.design.design_from_field`;
    field is "smoothest", "min_curvature", "max_curvature" or (n, 3) directions."""
    g = spec["global"]
    if not isinstance(g, dict):
        raise CWFError("global: expected an object")
    if "sources" in spec or "source_points" in spec:
        raise CWFError("spec: give either 'global' or sources, not both")
    for key in ("wavelength", "amplitude"):
        if key not in g:
            raise CWFError(f"global: missing key '{key}'")
    try:
        lam = spec_number(g, ("wavelength",), None)
    except CWFError as err:
        raise CWFError(f"global.{err}") from None
    amp = g["amplitude"]
    if not _is_number(amp) or amp < 0:
        raise CWFError(f"global.amplitude: expected a number >= 0, got {excerpt(amp)}")
    direction = g.get("direction", "smoothest")
    if isinstance(direction, str):
        return lam, float(amp), direction
    ok = isinstance(direction, list) and len(direction) == 3 and all(map(_is_number, direction))
    if not ok:
        raise CWFError(f"global.direction: expected \"smoothest\", \"min_curvature\", "
                       f"\"max_curvature\" or [x, y, z], got {excerpt(direction)}")
    return lam, float(amp), np.tile(np.asarray(direction, dtype=np.float64), (n_vertices, 1))
