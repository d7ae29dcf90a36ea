"""Build the bearing FMU: operating table (solver), NumPy run time and pythonfmu slave.

``build_fmu`` stages ``<module>.py`` (the slave of ``fmus/wlbfmu_bearing.py``, renamed for a
custom model name), the NumPy-only run time as ``<module>_<part>.py`` for each part in
:data:`RUNTIME_MODULES` (:mod:`wlbfmu.fmu.runtime` and its siblings) and ``wlbfmu_table.npz``,
runs ``python -m pythonfmu build`` in a subprocess (pythonfmu imports the script and edits
``sys.path``; a child process keeps that out of ours), then adds the units pythonfmu 0.7 cannot
write (``UnitDefinitions``, ``unit``/``displayUnit`` per variable) to ``modelDescription.xml``
and writes ``<model>_OspModelDescription.xml`` beside the FMU.
"""

from __future__ import annotations

import keyword
import math
import re
import shutil
import subprocess
import sys
import tempfile
import time
import zipfile
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from xml.etree import ElementTree as ET

from solver.errors import InputError

from ..errors import FmuBuildError  # defined in the one exception tree; importable from here too
from .interface import VARIABLES
from .table import OperatingTable, save_table

__all__ = ["BuildResult", "FmuBuildError", "build_fmu", "slave_template"]

DEFAULT_NAME = "WlbfmuBearing"
TEMPLATE_MODULE = "wlbfmu_bearing"
TEMPLATE_CLASS = "WlbfmuBearing"
#: The modules copied into the FMU as ``<module>_<part>.py`` (the run time and the variable table):
#: NumPy only, each importing its siblings under the same prefix.
RUNTIME_MODULES = ("runtime", "numerics", "operating", "model", "interface", "states")
_NAME = re.compile(r"^[A-Z][A-Za-z0-9]{0,62}$")
#: The FMU's entry script. pythonfmu 0.7 compiles and executes this file at every instantiation
#: (and keeps part of what that allocates), so it only subclasses the slave of ``<module>_impl``,
#: which Python imports once per process.
ENTRY = '''"""Entry point of the {name} FMU (wlbfmu): the slave is {template} of the _impl module."""
import ctypes
import importlib

_impl = importlib.import_module(__name__ + "_impl")
# pythonfmu 0.7 drops one reference to this module's globals at every instantiation (a borrowed
# reference released in its findClass). Give it one it can drop, outside Python's own
# bookkeeping: a reference held in a Python list is released again at interpreter exit, after
# which pythonfmu's teardown frees the dict twice (heap corruption at exit).
ctypes.pythonapi.Py_IncRef(ctypes.py_object(globals()))


class {name}(_impl.{template}):
    """Water-lubricated stern-tube bearing: friction-induced vibration and stability index."""
'''

#: Units: name → (SI base-unit exponents, factor to SI). FMI 2.0 BaseUnit attributes.
UNITS = {
    "N": ({"kg": 1, "m": 1, "s": -2}, 1.0),
    "rpm": ({"rad": 1, "s": -1}, math.pi / 30.0),
    "m": ({"m": 1}, 1.0),
    "m/s": ({"m": 1, "s": -1}, 1.0),
    "m/s2": ({"m": 1, "s": -2}, 1.0),
    "1/s": ({"s": -1}, 1.0),
    "Hz": ({"s": -1}, 1.0),
    "rad": ({"rad": 1}, 1.0),
    "N/m": ({"kg": 1, "s": -2}, 1.0),
    "N.m": ({"kg": 1, "m": 2, "s": -2}, 1.0),
    "kg": ({"kg": 1}, 1.0),
    "s": ({"s": 1}, 1.0),
}
#: Display units: unit → [(display name, factor)], value_display = factor · value.
DISPLAY = {"rad": [("deg", 180.0 / math.pi)], "m": [("um", 1e6)]}
#: Variable → unit, display unit, OSP-IS groups: from the one variable table.
VARIABLE_UNITS = {v.name: v.unit for v in VARIABLES if v.unit}
DISPLAY_OF = {v.name: v.display for v in VARIABLES if v.display}


def _osp_groups() -> tuple[tuple[str, str, tuple[str, ...]], ...]:
    """(group type, group name, variables) in the table's order of first appearance."""
    groups: dict[tuple[str, str], list[str]] = {}
    for v in VARIABLES:
        if v.osp:
            groups.setdefault(v.osp, []).append(v.name)
    return tuple((kind, name, tuple(names)) for (kind, name), names in groups.items())


OSP_GROUPS = _osp_groups()
OSP_NS = "https://open-simulation-platform.com/OspModelDescription/1.0.0"
OSP_BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


@dataclass(frozen=True)
class BuildResult:
    """What ``build_fmu`` wrote.

    Attributes
    ----------
    fmu : Path
    osp_description : Path
        ``<model>_OspModelDescription.xml`` beside the FMU.
    table_seconds, pack_seconds : float
        Wall time of the table build and of packing [s].
    """

    fmu: Path
    osp_description: Path
    table_seconds: float
    pack_seconds: float


def slave_template() -> str:
    """Source of the slave script ``fmus/wlbfmu_bearing.py`` (installed or from the checkout)."""
    try:
        return (resources.files("wlbfmu.fmu.definitions") / f"{TEMPLATE_MODULE}.py").read_text()
    except ModuleNotFoundError:  # editable install: the definitions live in the repository's fmus/
        return (Path(__file__).resolve().parents[2] / "fmus" / f"{TEMPLATE_MODULE}.py").read_text()


def _module_name(model: str) -> str:
    """The slave's module for model name ``model``, unique to it.

    Snake case of a name without underscores is one-to-one, and the ``_fmu`` ending keeps the
    modules of one FMU (``<module>``, ``<module>_impl``, ``<module>_runtime`` ...) apart from
    those of every other name and of the default's (``wlbfmu_bearing``...). It was
    ``wlbfmu_<snake>`` with the ``wlbfmu_`` prefix dropped: ``Bearing`` was the default FMU's own
    module, ``Foo`` and ``WlbfmuFoo`` shared one, and the second FMU of such a pair failed to load.
    """
    if model == DEFAULT_NAME:
        return TEMPLATE_MODULE
    return "wlbfmu_" + re.sub(r"(?<!^)(?=[A-Z])", "_", model).lower() + "_fmu"


def check_name(name: str) -> str:
    """``name`` if it can name an FMU (model identifier, file and class name), else InputError.

    Called before any work: the table is solved first, and a name refused after it lost it.
    """
    if not isinstance(name, str) or not _NAME.match(name) or keyword.iskeyword(name):
        raise InputError("name", name, "a model name: a capital letter, then letters or digits (≤ 63), "
                         "not a Python keyword (None, True, False)")
    return name


def check_destination(out: str | Path, name: str) -> Path:
    """The FMU's path in ``out``, or InputError when something that is not a file is in its way
    (a folder named ``<NAME>.fmu``: found only after the table and the pack, it left the FMU
    under its temporary name)."""
    fmu = Path(out) / f"{name}.fmu"
    if fmu.exists() and not fmu.is_file():
        raise InputError("out", str(fmu), f"a folder where {name}.fmu can be written (a folder of that "
                         "name is in the way)")
    return fmu


def build_fmu(table: OperatingTable, out: str | Path = "fmus/build", name: str = DEFAULT_NAME) -> BuildResult:
    """Pack an FMU around ``table``.

    Parameters
    ----------
    table : OperatingTable
        From :func:`wlbfmu.fmu.table.build_table`.
    out : path
        Destination folder (created).
    name : str
        Model name (= modelIdentifier and FMU file name): a letter then letters and digits. The
        slave module is named after it, so FMUs of different names load side by side.
    """
    check_name(name)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    check_destination(out, name)
    module = _module_name(name)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="wlbfmu_build_") as tmp:
        stage = Path(tmp)
        script = stage / f"{module}.py"
        script.write_text(ENTRY.format(name=name, template=TEMPLATE_CLASS))
        (stage / f"{module}_impl.py").write_text(slave_template())
        copies = []
        for part in RUNTIME_MODULES:
            copies.append(stage / f"{module}_{part}.py")
            shutil.copy2(Path(__file__).with_name(f"{part}.py"), copies[-1])
        npz = save_table(table, stage / "wlbfmu_table.npz")
        cmd = [sys.executable, "-m", "pythonfmu", "build", "-f", str(script), "-d", str(stage / "fmu"),
               "--handle-state", "--serialize-state", str(stage / f"{module}_impl.py"),
               *map(str, copies), str(npz)]
        proc = subprocess.run(cmd, capture_output=True, text=True, cwd=stage, check=False)
        built = stage / "fmu" / f"{name}.fmu"
        if proc.returncode != 0 or not built.is_file():
            raise FmuBuildError(f"pythonfmu build failed (exit {proc.returncode}): "
                                f"{(proc.stderr or proc.stdout).strip()[-2000:]}")
        fmu = out / f"{name}.fmu"
        # Written beside its final name, then renamed (atomic on one file system): an interrupted
        # build left an empty archive under the final name, which the demo then reused.
        partial = out / f".{name}.fmu.partial"
        _add_units(built, partial)
        partial.replace(fmu)
    osp = write_osp_description(out / f"{name}_OspModelDescription.xml")
    from .variables import variables_markdown

    (out / f"{name}_variables.md").write_text(f"# {name}: FMU variables\n\n{variables_markdown(fmu)}\n")
    return BuildResult(fmu, osp, float(table.meta.get("build_seconds", math.nan)), time.perf_counter() - t0)


def _unit_definitions() -> ET.Element:
    defs = ET.Element("UnitDefinitions")
    for unit, (exps, factor) in UNITS.items():
        u = ET.SubElement(defs, "Unit", name=unit)
        attrs = {k: str(v) for k, v in exps.items()}
        if factor != 1.0:
            attrs["factor"] = repr(factor)
        ET.SubElement(u, "BaseUnit", attrs)
        for disp, f in DISPLAY.get(unit, []):
            ET.SubElement(u, "DisplayUnit", name=disp, factor=repr(f))
    return defs


def _add_units(src: Path, dest: Path) -> None:
    """Copy the FMU, completing modelDescription.xml from the variable table.

    pythonfmu 0.7 writes neither units nor ranges, and writes every output ``initial="exact"``
    with a start value and without dependencies. Added here: ``UnitDefinitions``, ``unit`` /
    ``displayUnit``, ``min`` / ``max`` of the inputs and parameters, outputs ``initial="calculated"``
    without a start (the slave computes them from the current inputs, also in initialisation mode),
    and ``<ModelStructure>`` with each output's direct-feedthrough inputs and ``InitialUnknowns``.
    """
    table = {v.name: v for v in VARIABLES}
    with zipfile.ZipFile(src) as zin:
        root = ET.fromstring(zin.read("modelDescription.xml"))
        cs = root.find("CoSimulation")
        index = list(root).index(cs) + 1 if cs is not None else 0
        root.insert(index, _unit_definitions())
        svs = list(root.iter("ScalarVariable"))
        position = {sv.get("name"): i + 1 for i, sv in enumerate(svs)}  # FMI indices are 1-based
        for sv in svs:
            v = table[sv.get("name")]
            kind = sv.find(v.type)
            if v.unit:
                kind.set("unit", v.unit)
            if v.display:
                kind.set("displayUnit", v.display)
            if v.low is not None:
                kind.set("min", repr(v.low) if v.type == "Real" else str(int(v.low)))
                kind.set("max", repr(v.high) if v.type == "Real" else str(int(v.high)))
            if v.causality == "output":
                sv.set("initial", "calculated")
                kind.attrib.pop("start", None)
        structure = root.find("ModelStructure")
        for child in list(structure):
            structure.remove(child)
        outs = ET.SubElement(structure, "Outputs")
        init = ET.SubElement(structure, "InitialUnknowns")
        for sv in svs:
            v = table[sv.get("name")]
            if v.causality == "output":
                deps = " ".join(str(position[d]) for d in v.depends)
                ET.SubElement(outs, "Unknown", index=str(position[v.name]), dependencies=deps)
                ET.SubElement(init, "Unknown", index=str(position[v.name]))
        ET.indent(root)
        xml = ET.tostring(root, encoding="UTF-8", xml_declaration=True)
        with zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as zout:
            for item in zin.infolist():
                data = xml if item.filename == "modelDescription.xml" else zin.read(item.filename)
                zout.writestr(item, data)


def write_osp_description(path: str | Path) -> Path:
    """OSP-IS model description: units and variable groups (load, speed, torque, motion)."""
    ET.register_namespace("", OSP_NS)
    root = ET.Element(f"{{{OSP_NS}}}OspModelDescription", version="1.0")
    defs = ET.SubElement(root, f"{{{OSP_NS}}}UnitDefinitions")
    used = {VARIABLE_UNITS[v] for _, _, vs in OSP_GROUPS for v in vs if v in VARIABLE_UNITS}
    for unit in sorted(used):
        exps, factor = UNITS[unit]
        u = ET.SubElement(defs, f"{{{OSP_NS}}}Unit", name=unit)
        attrs = {b: str(exps.get(b, 0)) for b in OSP_BASE}
        attrs.update(factor=repr(factor), offset="0.0")
        ET.SubElement(u, f"{{{OSP_NS}}}BaseUnit", attrs)
    groups = ET.SubElement(root, f"{{{OSP_NS}}}VariableGroups")
    for kind, name, variables in OSP_GROUPS:
        g = ET.SubElement(groups, f"{{{OSP_NS}}}{kind}", name=name)
        for v in variables:
            attrs = {"ref": v}
            if v in VARIABLE_UNITS:
                attrs["unit"] = VARIABLE_UNITS[v]
            ET.SubElement(g, f"{{{OSP_NS}}}Variable", attrs)
    ET.indent(root)
    path = Path(path)
    path.write_bytes(ET.tostring(root, encoding="utf-8", xml_declaration=True))
    return path
