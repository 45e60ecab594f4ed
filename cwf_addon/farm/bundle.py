"""Render-farm job bundles: Open Job Description (``jobtemplate-2023-09``) for a bake.

``farm-job`` (:mod:`cwf_addon.cli`) opens the shot, lists each object's segments exactly as
the bake does (:func:`cwf_addon.bake.segments.segment_tasks_of`) and writes a job bundle folder
(atomically, :func:`core.atomic.atomic_folder`; an existing folder that is not a bundle is
refused):

``template.yaml``
    Job parameters ``BlendFile`` (PATH, FILE, dataFlow IN), ``OutputDir`` (PATH, DIRECTORY,
    OUT), ``CacheDir`` (PATH, DIRECTORY, INOUT) — so a farm maps and transfers them — and
    ``WorkerCommand`` (STRING, the command that runs our CLI on a worker; its default is
    the ``--worker-command`` given). PATH parameters have no default (OpenJD allows only
    paths inside the bundle folder); their values are in ``parameter_values.yaml``.
    Steps: ``Solve`` (one task per object × segment), ``Bake`` (depends on Solve; one task
    per object), optional ``Render`` (depends on Bake; object × frame chunk).
``parameter_values.yaml``
    The same values as absolute paths, in the ``parameterValues`` list form that
    ``deadline bundle submit`` reads.

Solve's parameter space is one step with the association ``(Object, Segment)`` of two
equally long lists (``A A B B`` / ``0 1 0 1``) rather than the product ``Object *
Segment``: objects may have different segment counts, and one step keeps one dependency
for Bake (a farm still runs its tasks in parallel).

Tasks run through ``bash -c 'exec <WorkerCommand> "$@"'`` with every path passed as its
own argument, so paths with spaces or quotes arrive verbatim; only the worker command is
split into words (Linux and macOS workers; see the README for Windows). Values go as
``--object=<value>`` (a name beginning with ``-`` stays a value). The job parameter
``AddonPath`` (default: the folder holding this ``cwf_addon``) is put in front of
``PYTHONPATH``, so a ``python -m cwf_addon`` worker command runs without a hand-set
environment.

OpenJD reads ``{{ … }}`` in template strings as expressions, so an object name with a
brace is written as ``cwf-hex:<hex of its UTF-8 bytes>`` (:func:`encode_name`; so is a name
that begins with that prefix) and the tasks decode it (:func:`decode_name`).
"""
from __future__ import annotations

import json
import os
from pathlib import Path

from ... import core
from ...core import atomic

SPEC = "jobtemplate-2023-09"
DEFAULT_WORKER = "blender -b --factory-startup -c cwf"
DEFAULT_CHUNK = 10
HEX = "cwf-hex:"
ADDON_PATH = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
"""The folder that holds this ``cwf_addon`` package (AddonPath's default)."""


def encode_name(name):
    """An object name as a template may hold it: as it is, or ``cwf-hex:…`` when it has a
    brace (OpenJD's ``{{ }}``) or begins with the prefix."""
    name = str(name)
    if "{" in name or "}" in name or name.startswith(HEX):
        return HEX + name.encode("utf-8").hex()
    return name


def decode_name(value):
    """The object name of an :func:`encode_name` value (CWFError when malformed)."""
    value = str(value)
    if not value.startswith(HEX):
        return value
    try:
        return bytes.fromhex(value[len(HEX):]).decode("utf-8")
    except ValueError:
        raise core.CWFError(f"--object: {value[:60]!r} is not a valid encoded name") from None


# ------------------------------------------------------------------ YAML (no PyYAML in Blender)
def to_yaml(value, indent=0):
    """YAML text of nested dicts / lists / str / int / bool; every string is a JSON
    (= YAML double-quoted) scalar, so no value is ever re-typed by a YAML reader."""
    pad = " " * indent
    if isinstance(value, dict):
        if not value:
            return pad + "{}\n"
        out = []
        for k, v in value.items():
            if isinstance(v, (dict, list)) and v:
                out.append(f"{pad}{k}:\n{to_yaml(v, indent + 2)}")
            else:
                out.append(f"{pad}{k}: {_scalar(v)}\n")
        return "".join(out)
    if isinstance(value, list):
        if not value:
            return pad + "[]\n"
        out = []
        for v in value:
            if isinstance(v, (dict, list)) and v:
                body = to_yaml(v, indent + 2)
                out.append(f"{pad}- {body[indent + 2:]}")
            else:
                out.append(f"{pad}- {_scalar(v)}\n")
        return "".join(out)
    return pad + _scalar(value) + "\n"


def _scalar(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, (dict, list)):
        return "{}" if isinstance(v, dict) else "[]"
    return json.dumps(str(v), ensure_ascii=False)


# ------------------------------------------------------------------ planning (bpy)
def plan_objects(names=None, frames=None):
    """[(object name, segment count)] of the open file (the count covers every baked layer:
    the Solve tasks are object × layer × segment): ``names`` (in order, duplicates
    refused) or every mesh object with wrinkle keyframes. Raises CWFError on a missing
    object or one without keyframes (so no bundle is written)."""
    import bpy

    from . import tasks as farm_tasks
    from ..data.storage import get_keyframes
    if not names:
        names = [o.name for o in bpy.data.objects
                 if o.type == 'MESH' and any(len(x.keyframes) for x in o.cwf.layers)]
        if not names:
            raise core.CWFError("--object: the file has no mesh object with wrinkle "
                                 "keyframes")
    seen = {}
    out = []
    for i, name in enumerate(names):
        stem = farm_tasks.safe_name(name)
        if stem in seen:
            raise core.CWFError(f"--object[{i}]: '{name}' and '{seen[stem]}' map to the same "
                                 f"output name '{stem}'")
        seen[stem] = name
        obj = farm_tasks.find_object(name)
        from ..data import layers
        for layer in layers.baked(obj):
            get_keyframes(obj, layer=layer)  # topology check of every baked layer's keyframes
        _, _, tasks, _ = farm_tasks.object_segments(obj, frames)
        out.append((name, len(tasks)))
    return out


def bake_frame_range(names, frames=None):
    """(A, B) the bakes cover: ``frames`` or the union of the objects' bake ranges."""
    import bpy
    if frames is not None:
        return frames
    scene = bpy.context.scene
    lo, hi = [], []
    for name in names:
        s = bpy.data.objects[name].cwf
        a, b = (s.frame_start, s.frame_end) if s.use_frame_range else \
            (scene.frame_start, scene.frame_end)
        lo.append(a)
        hi.append(b)
    return min(lo), max(hi)


# ------------------------------------------------------------------ template (plain data)
def _path_param(name, kind, flow, description):
    # No default: OpenJD allows only defaults inside the bundle folder; the values are in
    # parameter_values.yaml (openjd_run_args gives them to ``openjd run``).
    return {"name": name, "type": "PATH", "objectType": kind, "dataFlow": flow,
            "description": description}


def _action(subcommand, args):
    """An onRun action: bash runs ``<WorkerCommand> subcommand args…`` (args verbatim) with
    AddonPath in front of PYTHONPATH."""
    script = ('PYTHONPATH="$1${PYTHONPATH:+:$PYTHONPATH}"; export PYTHONPATH; shift; '
              'exec {{Param.WorkerCommand}} "$@"')
    return {"actions": {"onRun": {
        "command": "bash",
        "args": ["-c", script, "cwf", "{{Param.AddonPath}}", subcommand, *args]}}}


def job_template(objects, blend, output, cache, *, frames=None, levels=None,
                 pc2=False, worker_command=DEFAULT_WORKER, render=None,
                 chunk=DEFAULT_CHUNK):
    """(template dict, parameter values dict) of the job.

    Parameters
    ----------
    objects : list of (name, segment count)
    blend, output, cache : paths (the shot, the output folder, the cache folder)
    frames : (A, B) or None   passed to every task as ``--frames``
    levels : int or None
    pc2 : bool                PC2 files instead of shape keys
    render : (A, B) or None   add the Render step over these frames, ``chunk`` per task
    """
    base = ["--blend", "{{Param.BlendFile}}"]
    extra = []
    if frames is not None:
        extra += ["--frames", f"{frames[0]}:{frames[1]}"]
    name = Path(blend).name
    params = [
        _path_param("BlendFile", "FILE", "IN", "the shot .blend"),
        _path_param("OutputDir", "DIRECTORY", "OUT",
                    "baked .blend files (and PC2 caches, renders)"),
        _path_param("CacheDir", "DIRECTORY", "INOUT",
                    "solved segments (shared by the Solve and Bake tasks)"),
        {"name": "WorkerCommand", "type": "STRING", "default": worker_command,
         "description": "command that runs the cwf CLI on a worker, e.g. "
                        f"'{DEFAULT_WORKER}' or '/path/to/python -m cwf_addon'"},
        {"name": "AddonPath", "type": "STRING", "default": ADDON_PATH,
         "description": "folder holding the cwf_addon package on the workers (put in "
                        "front of PYTHONPATH for a 'python -m cwf_addon' worker command)"},
    ]
    steps = []
    solve_obj = [encode_name(n) for n, s in objects for _ in range(s)]
    solve_seg = [i for _, s in objects for i in range(s)]
    if solve_obj:
        steps.append({
            "name": "Solve",
            "parameterSpace": {
                "taskParameterDefinitions": [
                    {"name": "Object", "type": "STRING", "range": solve_obj},
                    {"name": "Segment", "type": "INT", "range": solve_seg}],
                "combination": "(Object, Segment)"},
            "script": _action("farm-solve", base + [
                "--cache", "{{Param.CacheDir}}", "--object={{Task.Param.Object}}",
                "--segment", "{{Task.Param.Segment}}", *extra])})
    bake_args = base + ["--cache", "{{Param.CacheDir}}", "--out", "{{Param.OutputDir}}",
                        "--object={{Task.Param.Object}}", *extra]
    if levels is not None:
        bake_args += ["--levels", str(int(levels))]
    if pc2:
        bake_args.append("--pc2")
    bake = {"name": "Bake",
            "parameterSpace": {"taskParameterDefinitions": [
                {"name": "Object", "type": "STRING",
                 "range": [encode_name(n) for n, _ in objects]}]},
            "script": _action("farm-bake", bake_args)}
    if solve_obj:
        bake["dependencies"] = [{"dependsOn": "Solve"}]
    steps.append(bake)
    if render is not None:
        a, b = render
        chunks = [f"{s}:{min(s + chunk - 1, b)}" for s in range(a, b + 1, chunk)]
        from .tasks import safe_name
        stems = [safe_name(n) for n, _ in objects]
        steps.append({
            "name": "Render",
            "dependencies": [{"dependsOn": "Bake"}],
            "parameterSpace": {
                "taskParameterDefinitions": [
                    {"name": "File", "type": "STRING", "range": stems},
                    {"name": "Frames", "type": "STRING", "range": chunks}],
                "combination": "File * Frames"},
            "script": _action("farm-render", [
                "--baked", "{{Param.OutputDir}}", "--file", "{{Task.Param.File}}",
                "--frames", "{{Task.Param.Frames}}"])})
    title = name.replace("{", "(").replace("}", ")")     # no OpenJD expression
    template = {"specificationVersion": SPEC, "name": f"CWF bake {title}",
                "description": "Complex Wrinkle Fields bake: per-segment solves, then one "
                               "bake per object (cwf_addon farm-job)",
                "parameterDefinitions": params, "steps": steps}
    values = {"BlendFile": str(Path(blend).resolve()), "OutputDir": str(Path(output).resolve()),
              "CacheDir": str(Path(cache).resolve()), "WorkerCommand": worker_command}
    return template, values


def openjd_run_args(values):
    """``-p NAME=VALUE`` arguments of ``openjd run`` for the PATH parameters' values."""
    out = []
    for k, v in values.items():
        if k not in ("WorkerCommand", "AddonPath"):
            out += ["-p", f"{k}={v}"]
    return out


def parameter_values_yaml(values):
    """``parameter_values.yaml`` text (``parameterValues: [{name, value}]``)."""
    return to_yaml({"parameterValues": [{"name": k, "value": v} for k, v in values.items()]})


def write_bundle(bundle, template, values, note=None):
    """Write the bundle folder atomically; returns its Path."""
    bundle = Path(bundle)
    with atomic.atomic_folder(bundle, what="--out", note=note) as tmp:
        (tmp / "template.yaml").write_text(
            "# Open Job Description job template written by cwf_addon farm-job\n"
            + to_yaml(template), encoding="utf-8")
        (tmp / "parameter_values.yaml").write_text(parameter_values_yaml(values),
                                                   encoding="utf-8")
    return bundle


def count_tasks(template):
    """{step name: number of tasks} of a template written by :func:`job_template`."""
    out = {}
    for st in template["steps"]:
        defs = st.get("parameterSpace", {}).get("taskParameterDefinitions", [])
        comb = st.get("parameterSpace", {}).get("combination", "")
        if not defs:
            out[st["name"]] = 1
        elif comb.startswith("("):
            out[st["name"]] = len(defs[0]["range"])
        else:
            n = 1
            for d in defs:
                n *= len(d["range"])
            out[st["name"]] = n
    return out
